//! Values written to their own positions of a new array from all threads at once: how per-point
//! results in the tank cloud's order go back to the input's order (tank point i is input point
//! `used[i]`, a scatter over all memory: one thread alone took ~80 ms for the deviations of 10 M
//! points).

use rayon::prelude::*;
use std::sync::atomic::{AtomicU32, Ordering};

/// An array of `n` words, `fill` but where `writes` put (position, value). Relaxed atomic stores
/// (plain stores on common targets): should two writes share a position, one of them stands.
pub fn scatter_u32(
    n: usize,
    fill: u32,
    writes: impl ParallelIterator<Item = (u32, u32)>,
) -> Vec<u32> {
    let out: Vec<AtomicU32> = (0..n)
        .into_par_iter()
        .map(|_| AtomicU32::new(fill))
        .collect();
    writes.for_each(|(at, v)| out[at as usize].store(v, Ordering::Relaxed));
    // In place (same size and alignment): no second array of n words.
    out.into_iter().map(AtomicU32::into_inner).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_land_where_they_are_sent_and_the_rest_keep_the_fill() {
        let at: Vec<u32> = (0..100_000u32).map(|i| (i * 7919) % 200_000).collect();
        let out = scatter_u32(200_000, u32::MAX, at.par_iter().map(|&a| (a, a + 1)));
        let written: std::collections::HashSet<u32> = at.iter().copied().collect();
        for (k, &v) in out.iter().enumerate() {
            let expect = if written.contains(&(k as u32)) {
                k as u32 + 1
            } else {
                u32::MAX
            };
            assert_eq!(v, expect, "position {k}");
        }
    }
}
