//! Density clustering of points lying in one plane, used to keep a webframe's largest connected part
//! (paper, Sec. II-E3, "DBSCAN ... retain only the largest cluster").
//!
//! This is DBSCAN on a grid of cells of side eps, as in grid-based DBSCAN variants: a cell is a core
//! cell when the 3×3 cells around it hold at least `min_points` points, core cells that touch are
//! one cluster, and an occupied non-core cell touching a core cell is its border. Exact point-wise
//! DBSCAN costs O(n·k) distance tests, ~10⁹ for the million points of one webframe of a dense scan;
//! this is O(n) and gives the same largest cluster up to one cell along its edge.

use glam::Vec2;
use rustc_hash::FxHashMap as HashMap;

/// Cluster id per point (`None` = noise).
pub fn dbscan(points: &[Vec2], eps: f32, min_points: usize) -> Vec<Option<u32>> {
    let key = |p: Vec2| ((p.x / eps).floor() as i32, (p.y / eps).floor() as i32);
    let mut count: HashMap<(i32, i32), u32> = HashMap::default();
    for p in points {
        *count.entry(key(*p)).or_default() += 1;
    }
    let around =
        |c: (i32, i32)| (-1..=1).flat_map(move |dx| (-1..=1).map(move |dy| (c.0 + dx, c.1 + dy)));
    let is_core =
        |c: (i32, i32)| around(c).filter_map(|n| count.get(&n)).sum::<u32>() as usize >= min_points;
    // Deterministic order: sorted cells.
    let mut cells: Vec<(i32, i32)> = count.keys().copied().collect();
    cells.sort_unstable();
    let mut cluster: HashMap<(i32, i32), u32> = HashMap::default();
    let mut next = 0u32;
    let mut stack = Vec::new();
    for &start in &cells {
        if cluster.contains_key(&start) || !is_core(start) {
            continue;
        }
        cluster.insert(start, next);
        stack.push(start);
        while let Some(c) = stack.pop() {
            for n in around(c) {
                if !count.contains_key(&n) || cluster.contains_key(&n) {
                    continue;
                }
                cluster.insert(n, next);
                if is_core(n) {
                    stack.push(n); // border cells join but do not extend the cluster
                }
            }
        }
        next += 1;
    }
    points
        .iter()
        .map(|p| cluster.get(&key(*p)).copied())
        .collect()
}

/// Indices of the members of the largest cluster.
pub fn largest_cluster(labels: &[Option<u32>]) -> Vec<usize> {
    let mut sizes: HashMap<u32, usize> = HashMap::default();
    for l in labels.iter().flatten() {
        *sizes.entry(*l).or_default() += 1;
    }
    let Some((&best, _)) = sizes
        .iter()
        .max_by_key(|(id, n)| (**n, std::cmp::Reverse(**id)))
    else {
        return Vec::new();
    };
    labels
        .iter()
        .enumerate()
        .filter(|(_, l)| **l == Some(best))
        .map(|(i, _)| i)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_blobs_and_noise() {
        let mut pts = Vec::new();
        for i in 0..20 {
            for j in 0..20 {
                pts.push(Vec2::new(i as f32 * 0.1, j as f32 * 0.1));
            }
        }
        for i in 0..5 {
            for j in 0..5 {
                pts.push(Vec2::new(10.0 + i as f32 * 0.1, j as f32 * 0.1));
            }
        }
        pts.push(Vec2::new(50.0, 50.0));
        let labels = dbscan(&pts, 0.3, 4);
        let big = labels[0].unwrap();
        assert!(labels[..400].iter().all(|l| *l == Some(big)));
        let small = labels[400].unwrap();
        assert_ne!(big, small);
        assert!(labels[400..425].iter().all(|l| *l == Some(small)));
        assert_eq!(labels[425], None);
        assert_eq!(largest_cluster(&labels).len(), 400);
    }
}
