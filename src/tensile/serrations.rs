//! Serrated plastic flow (Portevin–Le Chatelier effect), seed section 2.1.7, Figures 17–18.
//!
//! **Stress drops.** A stress drop Δσ_drop is the difference between a local maximum
//! (peak) and its successive local minimum. Drops are found with a hysteresis of
//! `h = max(k·σ_noise, min_drop)`: a peak is confirmed once the stress has fallen more
//! than h below it, the minimum once the stress has risen more than h above it, so noise
//! below h never makes a drop and a curve that only falls (necking) makes none. σ_noise
//! is the RMS residual of the elastic fit (or given).
//!
//! **Primary and secondary drops** (Figure 18a). In mixed serrations (A+B, C+B) the
//! drop magnitudes form two populations, and the type changes along the strain, so the
//! split is local: a drop is secondary (the mixed Type B) when a drop more than
//! `gap_ratio` times larger lies among its ten neighbours on either side; otherwise it
//! is primary (Type A, B or C).
//!
//! **Types** (seed's descriptions): relative to the general level of the curve (a moving
//! median over about two primary periods),
//!
//! * Type A: the stress rises abruptly *above* the general level and drops back to it —
//!   the peak lies a full drop above the level;
//! * Type B: drops and rises of the same order oscillate *about* the general level —
//!   the peak lies about half a drop above it;
//! * Type C: the stress drops *below* the general level and rises back to it — the peak
//!   lies at the level.
//!
//! The position index a = (σ_peak − σ_level)/Δσ_drop of each primary drop classifies it
//! (a > 0.65: A, a < 0.35: C, else B); a primary drop with secondary drops next to it is
//! mixed (A+B, C+B). Labels are smoothed by a majority over five neighbouring primary
//! drops and merged into strain segments, giving the type against strain (the serration
//! map, Figure 17b, when done over curves at several rates). The trend of Δσ_drop against
//! strain is a moving average over `trend_window` drops, for primary and secondary drops
//! separately (Figure 18b–e). The onset strain is the strain at the first drop's peak.

use serde::{Deserialize, Serialize};

/// Options of the serration analysis.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)]
pub struct SerrationOptions {
    /// Threshold in units of the noise RMS.
    #[serde(default = "d_k")]
    pub threshold_sigma: f64,
    /// Smallest drop counted regardless of noise, MPa.
    #[serde(default = "d_min_drop")]
    pub min_drop_MPa: f64,
    /// Ratio between neighbouring sorted magnitudes that separates primary and secondary.
    #[serde(default = "d_gap")]
    pub gap_ratio: f64,
    /// Drops per moving-average point of the Δσ trend.
    #[serde(default = "d_trend")]
    pub trend_window: usize,
    /// Fewer drops than this: no serrated flow (type `none`).
    #[serde(default = "d_min_drops")]
    pub min_drops: usize,
}

fn d_k() -> f64 {
    8.0
}
fn d_min_drop() -> f64 {
    0.2
}
fn d_gap() -> f64 {
    2.5
}
fn d_trend() -> usize {
    5
}
fn d_min_drops() -> usize {
    3
}

impl Default for SerrationOptions {
    fn default() -> Self {
        Self {
            threshold_sigma: d_k(),
            min_drop_MPa: d_min_drop(),
            gap_ratio: d_gap(),
            trend_window: d_trend(),
            min_drops: d_min_drops(),
        }
    }
}

/// One stress drop.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
pub struct StressDrop {
    /// Index of the peak.
    pub peak_index: usize,
    /// Index of the following minimum.
    pub min_index: usize,
    /// Strain at the peak.
    pub strain: f64,
    /// Δσ_drop, Pa.
    pub drop_pa: f64,
    /// Primary (true) or secondary (false).
    pub primary: bool,
    /// Position index a = (σ_peak − σ_level)/Δσ (primary drops; NaN-free: 0.5 if unknown).
    pub position: f64,
}

/// A strain range with one serration type.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct Segment {
    /// Strain at the first drop of the segment.
    pub from_strain: f64,
    /// Strain at the last drop of the segment.
    pub to_strain: f64,
    /// `A`, `B`, `C`, `A+B` or `C+B`.
    pub kind: String,
    /// Primary drops in the segment.
    pub drops: usize,
}

/// The serration analysis of one curve.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Serrations {
    /// Noise RMS used, Pa.
    pub noise_pa: f64,
    /// Hysteresis threshold h, Pa.
    pub threshold_pa: f64,
    /// All drops, in strain order.
    pub drops: Vec<StressDrop>,
    /// Strain at the first drop's peak.
    pub onset_strain: Option<f64>,
    /// Median Δσ over all drops, Pa.
    pub median_drop_pa: Option<f64>,
    /// Median primary Δσ, Pa.
    pub median_primary_pa: Option<f64>,
    /// Median secondary Δσ, Pa.
    pub median_secondary_pa: Option<f64>,
    /// Type segments along the strain.
    pub segments: Vec<Segment>,
    /// Overall type: the segment types in strain order joined by ` → `, or `none`.
    pub kind: String,
    /// Moving average of primary Δσ: (strain, Pa).
    pub trend_primary: Vec<(f64, f64)>,
    /// Moving average of secondary Δσ: (strain, Pa).
    pub trend_secondary: Vec<(f64, f64)>,
}

/// Find the stress drops between `from` and `to` (exclusive) with hysteresis `h` (Pa).
pub fn find_drops(strain: &[f64], stress: &[f64], from: usize, to: usize, h: f64) -> Vec<StressDrop> {
    let to = to.min(stress.len());
    let mut out = Vec::new();
    if to <= from + 2 {
        return out;
    }
    let mut peak = from;
    let mut min = from;
    let mut falling = false;
    for i in from + 1..to {
        if !falling {
            if stress[i] >= stress[peak] {
                peak = i;
            } else if stress[peak] - stress[i] > h {
                falling = true;
                min = i;
            }
        } else if stress[i] <= stress[min] {
            min = i;
        } else if stress[i] - stress[min] > h {
            out.push(StressDrop {
                peak_index: peak,
                min_index: min,
                strain: strain[peak],
                drop_pa: stress[peak] - stress[min],
                primary: true,
                position: 0.5,
            });
            falling = false;
            peak = i;
        }
    }
    out
}

fn median(v: &mut [f64]) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(|a, b| a.total_cmp(b));
    let n = v.len();
    Some(if n % 2 == 1 { v[n / 2] } else { 0.5 * (v[n / 2 - 1] + v[n / 2]) })
}

/// Mark drops primary or secondary (see module docs): a drop is secondary when the
/// largest drop among its `half_window` neighbours on each side is more than
/// `gap_ratio` times larger. Returns the number of secondary drops.
pub fn split_populations(drops: &mut [StressDrop], gap_ratio: f64, half_window: usize) -> usize {
    let mags: Vec<f64> = drops.iter().map(|d| d.drop_pa).collect();
    let mut n_sec = 0;
    for (i, d) in drops.iter_mut().enumerate() {
        let lo = i.saturating_sub(half_window);
        let hi = (i + half_window + 1).min(mags.len());
        let local_max = mags[lo..hi].iter().copied().fold(0.0, f64::max);
        d.primary = local_max <= gap_ratio * d.drop_pa;
        if !d.primary {
            n_sec += 1;
        }
    }
    n_sec
}

fn moving_average(points: &[(f64, f64)], w: usize) -> Vec<(f64, f64)> {
    if points.is_empty() {
        return vec![];
    }
    let w = w.max(1).min(points.len());
    (0..=points.len() - w)
        .map(|i| {
            let s = &points[i..i + w];
            (s.iter().map(|p| p.0).sum::<f64>() / w as f64, s.iter().map(|p| p.1).sum::<f64>() / w as f64)
        })
        .collect()
}

/// Analyse serrations on the plastic part `from..to` of a curve. `noise_pa` is the
/// noise RMS (e.g. the elastic fit's residual).
pub fn analyse(
    strain: &[f64],
    stress: &[f64],
    from: usize,
    to: usize,
    noise_pa: f64,
    opts: &SerrationOptions,
) -> Serrations {
    let h = (opts.threshold_sigma * noise_pa).max(opts.min_drop_MPa * 1e6);
    let mut drops = find_drops(strain, stress, from, to, h);
    let mut out = Serrations {
        noise_pa,
        threshold_pa: h,
        drops: vec![],
        onset_strain: None,
        median_drop_pa: None,
        median_primary_pa: None,
        median_secondary_pa: None,
        segments: vec![],
        kind: "none".into(),
        trend_primary: vec![],
        trend_secondary: vec![],
    };
    if drops.len() < opts.min_drops.max(1) {
        out.median_drop_pa = median(&mut drops.iter().map(|d| d.drop_pa).collect::<Vec<_>>());
        out.onset_strain = drops.first().map(|d| d.strain);
        out.drops = drops;
        return out;
    }
    split_populations(&mut drops, opts.gap_ratio, 10);
    // General level: the median stress between the neighbouring primary peaks (one
    // local period on each side; the first and last drop mirror their one neighbour).
    let prim: Vec<usize> = drops.iter().filter(|d| d.primary).map(|d| d.peak_index).collect();
    let to_c = to.min(stress.len());
    let mut j = 0usize;
    for d in drops.iter_mut().filter(|d| d.primary) {
        let i = d.peak_index;
        let before = if j > 0 { i - prim[j - 1] } else { prim.get(1).map_or(10, |n| n - i) };
        let after = if j + 1 < prim.len() { prim[j + 1] - i } else { before };
        let lo = i.saturating_sub(before).max(from);
        let hi = (i + after + 1).min(to_c);
        let mut win: Vec<f64> = stress[lo..hi].to_vec();
        let level = median(&mut win).unwrap_or(stress[i]);
        d.position = ((stress[i] - level) / d.drop_pa).clamp(-1.0, 2.0);
        j += 1;
    }
    // Per-primary labels.
    let primaries: Vec<StressDrop> = drops.iter().copied().filter(|d| d.primary).collect();
    let mut labels: Vec<String> = Vec::with_capacity(primaries.len());
    for (j, p) in primaries.iter().enumerate() {
        let base = if p.position > 0.65 {
            "A"
        } else if p.position < 0.35 {
            "C"
        } else {
            "B"
        };
        let prev = if j > 0 { primaries[j - 1].peak_index } else { from };
        let next = primaries.get(j + 1).map_or(to_c, |q| q.peak_index);
        let sec_near = drops.iter().any(|d| !d.primary && d.peak_index > prev && d.peak_index < next);
        labels.push(if sec_near && base != "B" { format!("{base}+B") } else { base.to_owned() });
    }
    // Majority smoothing over five neighbours.
    let smoothed: Vec<String> = (0..labels.len())
        .map(|j| {
            let lo = j.saturating_sub(2);
            let hi = (j + 3).min(labels.len());
            let mut best = (labels[j].clone(), 0usize);
            for cand in &labels[lo..hi] {
                let c = labels[lo..hi].iter().filter(|l| *l == cand).count();
                if c > best.1 || (c == best.1 && *cand == labels[j]) {
                    best = (cand.clone(), c);
                }
            }
            best.0
        })
        .collect();
    for (p, kind) in primaries.iter().zip(&smoothed) {
        match out.segments.last_mut() {
            Some(s) if s.kind == *kind => {
                s.to_strain = p.strain;
                s.drops += 1;
            }
            _ => {
                out.segments.push(Segment { from_strain: p.strain, to_strain: p.strain, kind: kind.clone(), drops: 1 })
            }
        }
    }
    // Merge single-drop segments into a neighbour (isolated outliers).
    let mut merged: Vec<Segment> = Vec::new();
    let mut pending: Option<Segment> = None;
    for s in out.segments.drain(..) {
        if s.drops == 1 && merged.is_empty() && pending.is_none() {
            pending = Some(s);
            continue;
        }
        let mut s = s;
        if let Some(p) = pending.take() {
            s.from_strain = p.from_strain;
            s.drops += p.drops;
        }
        match merged.last_mut() {
            Some(m) if s.drops == 1 || m.kind == s.kind => {
                m.to_strain = s.to_strain;
                m.drops += s.drops;
            }
            _ => merged.push(s),
        }
    }
    if let Some(p) = pending {
        merged.push(p);
    }
    out.segments = merged;
    out.kind = out.segments.iter().map(|s| s.kind.as_str()).collect::<Vec<_>>().join(" → ");
    out.onset_strain = drops.first().map(|d| d.strain);
    out.median_drop_pa = median(&mut drops.iter().map(|d| d.drop_pa).collect::<Vec<_>>());
    out.median_primary_pa = median(&mut drops.iter().filter(|d| d.primary).map(|d| d.drop_pa).collect::<Vec<_>>());
    out.median_secondary_pa = median(&mut drops.iter().filter(|d| !d.primary).map(|d| d.drop_pa).collect::<Vec<_>>());
    let pp: Vec<(f64, f64)> = drops.iter().filter(|d| d.primary).map(|d| (d.strain, d.drop_pa)).collect();
    let ss: Vec<(f64, f64)> = drops.iter().filter(|d| !d.primary).map(|d| (d.strain, d.drop_pa)).collect();
    out.trend_primary = moving_average(&pp, opts.trend_window);
    out.trend_secondary = moving_average(&ss, opts.trend_window);
    out.drops = drops;
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn drops_need_a_recovery_so_a_falling_neck_is_not_a_serration() {
        let e: Vec<f64> = (0..100).map(|i| i as f64 * 1e-3).collect();
        let s: Vec<f64> = e.iter().map(|&x| 400e6 - 1e9 * x).collect();
        assert!(find_drops(&e, &s, 0, 100, 1e6).is_empty());
        let s2 = [0.0, 10.0, 2.0, 3.0, 12.0, 11.0];
        let d = find_drops(&e[..6], &s2, 0, 6, 1.5);
        assert_eq!(d.len(), 1);
        assert_eq!((d[0].peak_index, d[0].min_index, d[0].drop_pa), (1, 2, 8.0));
    }

    #[test]
    fn populations_split_at_the_gap() {
        let mut d: Vec<StressDrop> = [8.0, 8.5, 1.0, 1.2, 9.0, 0.9, 1.1, 7.5]
            .iter()
            .enumerate()
            .map(|(i, &m)| StressDrop {
                peak_index: i,
                min_index: i,
                strain: 0.0,
                drop_pa: m,
                primary: true,
                position: 0.5,
            })
            .collect();
        assert_eq!(split_populations(&mut d, 2.5, 10), 4);
        assert_eq!(d.iter().filter(|x| x.primary).count(), 4);
        let mut one: Vec<StressDrop> = d.iter().filter(|x| x.primary).copied().collect();
        assert_eq!(split_populations(&mut one, 2.5, 10), 0);
    }
}
