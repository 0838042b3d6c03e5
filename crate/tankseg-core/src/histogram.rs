//! 1-D histograms and peak finding, for locating webframes along x and stringer decks along z.

use crate::config::PeakConfig;

/// A peak-height threshold the paper gives at its cloud size, for a cloud of `points_used`
/// points: scaled with the cloud (the config module says why), never below `peaks.min_points`.
pub fn scaled_min_height(min_peak_points: f32, points_used: usize, peaks: &PeakConfig) -> f32 {
    (min_peak_points * points_used as f32 / peaks.reference_points).max(peaks.min_points)
}

/// Equal-width bins over `[min, max]`.
#[derive(Clone, Debug)]
pub struct Histogram {
    pub min: f32,
    pub bin_width: f32,
    pub counts: Vec<u32>,
}

impl Histogram {
    pub fn new(values: impl Iterator<Item = f32>, min: f32, max: f32, bins: usize) -> Self {
        let bin_width = ((max - min) / bins as f32).max(1e-6);
        let mut counts = vec![0u32; bins];
        for v in values {
            let b = ((v - min) / bin_width).floor();
            if b >= 0.0 && (b as usize) < bins {
                counts[b as usize] += 1;
            }
        }
        Histogram {
            min,
            bin_width,
            counts,
        }
    }

    pub fn centre(&self, bin: usize) -> f32 {
        self.min + (bin as f32 + 0.5) * self.bin_width
    }

    /// Local maxima at least `min_height` high, as bin indices; a flat top counts once, at its middle.
    pub fn local_maxima(&self, min_height: f32) -> Vec<usize> {
        let c = &self.counts;
        let mut peaks = Vec::new();
        let mut i = 0;
        while i < c.len() {
            // Extent of the plateau starting at i.
            let mut j = i;
            while j + 1 < c.len() && c[j + 1] == c[i] {
                j += 1;
            }
            let left_lower = i == 0 || c[i - 1] < c[i];
            let right_lower = j + 1 == c.len() || c[j + 1] < c[i];
            if left_lower && right_lower && c[i] as f32 >= min_height && c[i] > 0 {
                peaks.push((i + j) / 2);
            }
            i = j + 1;
        }
        peaks
    }
}

/// Keeps the highest-scoring items and drops any within `min_distance` of one already kept
/// (scipy's `find_peaks(distance=…)` rule). Returns the kept items sorted by position.
pub fn suppress_close<T>(mut items: Vec<(f32, f32, T)>, min_distance: f32) -> Vec<(f32, f32, T)> {
    // (position, score, payload)
    items.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.total_cmp(&b.0)));
    let mut kept: Vec<(f32, f32, T)> = Vec::new();
    for item in items {
        if kept.iter().all(|k| (k.0 - item.0).abs() >= min_distance) {
            kept.push(item);
        }
    }
    kept.sort_by(|a, b| a.0.total_cmp(&b.0));
    kept
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn density_scaling_of_the_paper_threshold() {
        let peaks = PeakConfig::default();
        assert_eq!(scaled_min_height(500.0, 10_000_000, &peaks), 500.0);
        assert_eq!(scaled_min_height(500.0, 1_000_000, &peaks), 50.0);
        assert_eq!(scaled_min_height(500.0, 30_000_000, &peaks), 1500.0);
    }

    #[test]
    fn peaks_plateaus_and_threshold() {
        let h = Histogram {
            min: 0.0,
            bin_width: 1.0,
            counts: vec![0, 5, 1, 7, 7, 7, 2, 9, 0, 3],
        };
        assert_eq!(h.local_maxima(4.0), vec![1, 4, 7]);
        assert_eq!(h.local_maxima(8.0), vec![7]);
        assert_eq!(h.local_maxima(0.0), vec![1, 4, 7, 9]);
    }

    #[test]
    fn binning_and_centres() {
        let h = Histogram::new([0.1, 0.2, 2.5, 9.99, 10.0, -1.0].into_iter(), 0.0, 10.0, 10);
        assert_eq!(h.counts, vec![2, 0, 1, 0, 0, 0, 0, 0, 0, 1]);
        assert_eq!(h.centre(2), 2.5);
    }

    #[test]
    fn suppression_keeps_the_higher() {
        let kept = suppress_close(vec![(1.0, 5.0, 'a'), (2.0, 9.0, 'b'), (6.0, 1.0, 'c')], 3.0);
        let names: Vec<char> = kept.iter().map(|k| k.2).collect();
        assert_eq!(names, vec!['b', 'c']);
    }
}
