//! Deterministic data-parallel helpers.
//!
//! Work is cut into chunks of a *fixed* size ([`CHUNK`]), independent of the number of
//! threads; each chunk writes only its own outputs and every reduction is done per
//! chunk and then summed in chunk order. The result is therefore bitwise identical for
//! any thread count, and small problems run sequentially (no rayon overhead) through
//! the very same per-chunk code.

use rayon::prelude::*;

/// Items per work chunk.
pub const CHUNK: usize = 1024;

/// Below this many items the loops run on the calling thread.
pub const PAR_MIN: usize = 4096;

/// `true` when a loop over `n` items should use the rayon pool.
#[inline]
pub fn use_pool(n: usize) -> bool {
    n >= PAR_MIN && rayon::current_num_threads() > 1
}

/// Run `f(chunk_index, chunk)` over `CHUNK`-sized pieces of `a`, in parallel when worthwhile.
pub fn for_chunks<A: Send, F>(a: &mut [A], f: F)
where
    F: Fn(usize, &mut [A]) + Sync + Send,
{
    if use_pool(a.len()) {
        a.par_chunks_mut(CHUNK).enumerate().for_each(|(c, s)| f(c, s));
    } else {
        a.chunks_mut(CHUNK).enumerate().for_each(|(c, s)| f(c, s));
    }
}

/// As [`for_chunks`] over two arrays of equal length, chunked alike.
pub fn for_chunks2<A: Send, B: Send, F>(a: &mut [A], b: &mut [B], f: F)
where
    F: Fn(usize, &mut [A], &mut [B]) + Sync + Send,
{
    debug_assert_eq!(a.len(), b.len());
    if use_pool(a.len()) {
        a.par_chunks_mut(CHUNK).zip(b.par_chunks_mut(CHUNK)).enumerate().for_each(|(c, (s, t))| f(c, s, t));
    } else {
        a.chunks_mut(CHUNK).zip(b.chunks_mut(CHUNK)).enumerate().for_each(|(c, (s, t))| f(c, s, t));
    }
}

/// As [`for_chunks`] over three arrays of equal length, chunked alike.
pub fn for_chunks3<A: Send, B: Send, C: Send, F>(a: &mut [A], b: &mut [B], c: &mut [C], f: F)
where
    F: Fn(usize, &mut [A], &mut [B], &mut [C]) + Sync + Send,
{
    debug_assert_eq!(a.len(), b.len());
    debug_assert_eq!(a.len(), c.len());
    if use_pool(a.len()) {
        a.par_chunks_mut(CHUNK)
            .zip(b.par_chunks_mut(CHUNK))
            .zip(c.par_chunks_mut(CHUNK))
            .enumerate()
            .for_each(|(k, ((s, t), u))| f(k, s, t, u));
    } else {
        a.chunks_mut(CHUNK)
            .zip(b.chunks_mut(CHUNK))
            .zip(c.chunks_mut(CHUNK))
            .enumerate()
            .for_each(|(k, ((s, t), u))| f(k, s, t, u));
    }
}

/// Run `f(c, a_c, b_c)` over the work chunks `c`, each laid out as a piece of `ka` items
/// of `a` and one of `kb` items of `b` (the same chunk of bonds stored at different
/// strides), in parallel when worthwhile.
pub fn for_pieces2<A: Send, B: Send, F>(a: &mut [A], ka: usize, b: &mut [B], kb: usize, f: F)
where
    F: Fn(usize, &mut [A], &mut [B]) + Sync + Send,
{
    let n = a.len().div_ceil(ka);
    assert_eq!(n, b.len().div_ceil(kb), "one piece of each array per chunk");
    if use_pool(n * CHUNK) {
        a.par_chunks_mut(ka).zip(b.par_chunks_mut(kb)).enumerate().for_each(|(c, (s, t))| f(c, s, t));
    } else {
        a.chunks_mut(ka).zip(b.chunks_mut(kb)).enumerate().for_each(|(c, (s, t))| f(c, s, t));
    }
}

/// As [`for_pieces2`] over three arrays.
#[allow(clippy::too_many_arguments)]
pub fn for_pieces3<A: Send, B: Send, C: Send, F>(a: &mut [A], ka: usize, b: &mut [B], kb: usize, c: &mut [C], kc: usize, f: F)
where
    F: Fn(usize, &mut [A], &mut [B], &mut [C]) + Sync + Send,
{
    let n = a.len().div_ceil(ka);
    assert!(n == b.len().div_ceil(kb) && n == c.len().div_ceil(kc), "one piece of each array per chunk");
    if use_pool(n * CHUNK) {
        a.par_chunks_mut(ka)
            .zip(b.par_chunks_mut(kb))
            .zip(c.par_chunks_mut(kc))
            .enumerate()
            .for_each(|(k, ((s, t), u))| f(k, s, t, u));
    } else {
        a.chunks_mut(ka).zip(b.chunks_mut(kb)).zip(c.chunks_mut(kc)).enumerate().for_each(|(k, ((s, t), u))| f(k, s, t, u));
    }
}

/// Number of chunks covering `n` items.
pub fn chunks(n: usize) -> usize {
    n.div_ceil(CHUNK)
}
