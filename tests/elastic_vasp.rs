//! VASP result parsing on small files written after the VASP output formats:
//! a relaxation `vasprun.xml` with several ionic steps and an `OUTCAR` with several
//! energies; the final values are the ones taken. Unfinished runs are refused.

use std::fs;
use std::path::Path;

use matpipe::elastic::io::{A3, EV};
use matpipe::elastic::vasp::{parse_outcar, parse_vasprun, read_run};

const VASPRUN: &str = r#"<?xml version="1.0" encoding="ISO-8859-1"?>
<modeling>
 <generator>
  <i name="program" type="string">vasp </i>
  <i name="version" type="string">5.4.4.18Apr17-6-g9f103f2a35  </i>
 </generator>
 <incar>
  <i type="string" name="PREC">accurate</i>
  <i name="ENCUT">    440.00000000</i>
  <i type="int" name="ISIF">     4</i>
 </incar>
 <atominfo>
  <atoms>       4 </atoms>
  <types>       1 </types>
 </atominfo>
 <structure name="initialpos" >
  <crystal>
   <varray name="basis" >
    <v>       3.51800000       0.00000000       0.00000000 </v>
    <v>       0.00000000       3.51800000       0.00000000 </v>
    <v>       0.00000000       0.00000000       3.51800000 </v>
   </varray>
   <i name="volume">     43.53980583 </i>
  </crystal>
 </structure>
 <calculation>
  <scstep>
   <energy>
    <i name="e_fr_energy">    -21.70112233 </i>
    <i name="e_wo_entrp">    -21.70000000 </i>
    <i name="e_0_energy">    -21.70050000 </i>
   </energy>
  </scstep>
  <structure>
   <crystal>
    <i name="volume">     43.53980583 </i>
   </crystal>
  </structure>
  <energy>
   <i name="e_fr_energy">    -21.80000000 </i>
   <i name="e_wo_entrp">    -21.79900000 </i>
   <i name="e_0_energy">    -21.79950000 </i>
  </energy>
 </calculation>
 <calculation>
  <scstep>
   <energy>
    <i name="e_fr_energy">    -21.81000000 </i>
    <i name="e_wo_entrp">    -21.80900000 </i>
    <i name="e_0_energy">    -21.80950000 </i>
   </energy>
  </scstep>
  <structure>
   <crystal>
    <i name="volume">     43.60000000 </i>
   </crystal>
  </structure>
  <energy>
   <i name="e_fr_energy">    -21.83456789 </i>
   <i name="e_wo_entrp">    -21.83012345 </i>
   <i name="e_0_energy">    -21.83234567 </i>
  </energy>
 </calculation>
 <structure name="finalpos" >
  <crystal>
   <varray name="basis" >
    <v>       3.52000000       0.00000000       0.00000000 </v>
    <v>       0.00000000       3.52000000       0.00000000 </v>
    <v>       0.00000000       0.00000000       3.52000000 </v>
   </varray>
   <i name="volume">     43.61420800 </i>
  </crystal>
 </structure>
</modeling>
"#;

const OUTCAR: &str = " vasp.5.4.4.18Apr17-6-g9f103f2a35 (build Jun 19 2019) complex
 executed on             LinuxIFC date 2024.06.01  12:00:00
   Dimension of arrays:
   k-points           NKPTS =     35   k-points in BZ     NKDIM =     35   number of bands    NBANDS=     28
   number of dos      NEDOS =    301   number of ions     NIONS =      4
  VOLUME and BASIS-vectors are now :
 -----------------------------------------------------------------------------
  energy-cutoff  :      440.00
  volume of cell :       43.54
      direct lattice vectors                 reciprocal lattice vectors
     3.518000000  0.000000000  0.000000000     0.284252416  0.000000000  0.000000000
  FREE ENERGIE OF THE ION-ELECTRON SYSTEM (eV)
  ---------------------------------------------------
  free  energy   TOTEN  =       -21.80000000 eV

  energy  without entropy=      -21.79900000  energy(sigma->0) =      -21.79950000
  VOLUME and BASIS-vectors are now :
 -----------------------------------------------------------------------------
  energy-cutoff  :      440.00
  volume of cell :       43.61
      direct lattice vectors                 reciprocal lattice vectors
     3.520000000  0.000000000  0.000000000     0.284090909  0.000000000  0.000000000
  FREE ENERGIE OF THE ION-ELECTRON SYSTEM (eV)
  ---------------------------------------------------
  free  energy   TOTEN  =       -21.83456789 eV

  energy  without entropy=      -21.83012345  energy(sigma->0) =      -21.83234567
";

#[test]
fn vasprun_final_free_energy_and_finalpos_volume_are_taken() {
    let r = parse_vasprun(VASPRUN, Path::new("vasprun.xml")).unwrap();
    assert!((r.energy_j / EV - -21.83456789).abs() < 1e-9);
    assert!((r.volume_m3 / A3 - 43.614208).abs() < 1e-9);
    assert_eq!(r.atoms, Some(4));
}

#[test]
fn outcar_last_toten_and_last_volume_are_taken() {
    let r = parse_outcar(OUTCAR, Path::new("OUTCAR")).unwrap();
    assert!((r.energy_j / EV - -21.83456789).abs() < 1e-9);
    assert!((r.volume_m3 / A3 - 43.61).abs() < 1e-9);
    assert_eq!(r.atoms, Some(4));
}

#[test]
fn both_formats_agree_and_a_run_folder_prefers_vasprun() {
    let d = tempfile::tempdir().unwrap();
    fs::write(d.path().join("OUTCAR"), OUTCAR).unwrap();
    let o = read_run(d.path()).unwrap();
    assert!(o.file.ends_with("OUTCAR"));
    fs::write(d.path().join("vasprun.xml"), VASPRUN).unwrap();
    let x = read_run(d.path()).unwrap();
    assert!(x.file.ends_with("vasprun.xml"));
    assert_eq!(o.energy_j, x.energy_j);
    assert!((o.volume_m3 - x.volume_m3).abs() < 0.01 * A3);
}

#[test]
fn unfinished_or_foreign_files_are_refused_naming_the_file() {
    let cut = &VASPRUN[..VASPRUN.rfind("</calculation>").unwrap()];
    let e = parse_vasprun(cut, Path::new("run1/vasprun.xml")).unwrap_err().to_string();
    assert!(e.contains("run1/vasprun.xml") && e.contains("not closed"), "{e}");
    let bad = VASPRUN.replace("-21.83456789", "*************");
    let e = parse_vasprun(&bad, Path::new("run2/vasprun.xml")).unwrap_err().to_string();
    assert!(e.contains("run2/vasprun.xml") && e.contains("line") && e.contains("e_fr_energy"), "{e}");
    let e = parse_outcar("  running on    4 total cores\n", Path::new("run3/OUTCAR")).unwrap_err().to_string();
    assert!(e.contains("run3/OUTCAR") && e.contains("TOTEN"), "{e}");
    let e = read_run(&tempfile::tempdir().unwrap().path().join("nothing")).unwrap_err().to_string();
    assert!(e.contains("nothing"), "{e}");
}
