//! Turning points read in input coordinates into a [`Cloud`]: the offset, and the attributes.

use glam::DVec3;
use std::io::{BufRead, Read};
use tankseg_core::Cloud;

/// Where a cloud in input coordinates is best kept relative to: the per-axis median of (an even
/// sample of) its finite points, rounded to the metre. A NaN, an infinity or a far outlier
/// anywhere, the first point included, does not move it; the origin when no point is finite.
pub fn robust_origin(points: &[DVec3]) -> DVec3 {
    const SAMPLE: usize = 4096;
    let step = (points.len() / SAMPLE).max(1);
    let finite: Vec<DVec3> = points
        .iter()
        .step_by(step)
        .copied()
        .filter(|p| p.is_finite())
        .collect();
    if finite.is_empty() {
        return DVec3::ZERO;
    }
    let median = |axis: usize| {
        let mut v: Vec<f64> = finite.iter().map(|p| p[axis]).collect();
        let mid = v.len() / 2;
        *v.select_nth_unstable_by(mid, f64::total_cmp).1
    };
    DVec3::new(median(0), median(1), median(2)).round()
}

/// Collects points given in input coordinates (f64) into a [`Cloud`]: relative to an offset chosen
/// from the first few thousand finite points ([`robust_origin`]; the points before it is chosen
/// wait in f64), so large world coordinates keep their precision in f32 whatever the first point
/// is. Attributes the reader enables ([`CloudBuilder::enable`]) are kept point for point.
#[derive(Default)]
pub(crate) struct CloudBuilder {
    cloud: Cloud,
    offset: Option<DVec3>,
    /// Points read before the offset is chosen, input coordinates.
    pending: Vec<DVec3>,
    finite_pending: usize,
}

/// The offset is chosen once this many finite points are read...
pub(crate) const OFFSET_POINTS: usize = 4096;
/// ...or this many points of any kind (a file that starts with a million invalid points).
pub(crate) const MAX_PENDING: usize = 1 << 20;

/// One point's attributes, as a reader decoded them (intensity in the file's own units).
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct PointAttributes {
    pub intensity: f32,
    pub colour: [u8; 3],
    pub normal: glam::Vec3,
}

impl CloudBuilder {
    pub fn with_capacity(n: usize) -> CloudBuilder {
        let mut b = CloudBuilder::default();
        b.cloud.points.reserve(n);
        b
    }

    /// Keeps these attributes for every point pushed with [`CloudBuilder::push_with`].
    pub fn enable(&mut self, intensity: bool, colour: bool, normals: bool) {
        let n = self.cloud.points.capacity();
        let a = &mut self.cloud.attributes;
        a.intensity = intensity.then(|| Vec::with_capacity(n));
        a.colour = colour.then(|| Vec::with_capacity(n));
        a.normals = normals.then(|| Vec::with_capacity(n));
    }

    #[inline]
    pub fn push(&mut self, p: DVec3) {
        match self.offset {
            Some(o) => self.cloud.points.push((p - o).as_vec3()),
            None => self.wait(p),
        }
    }

    /// [`CloudBuilder::push`] for each of `points`, in order.
    pub fn push_all(&mut self, points: impl IntoIterator<Item = DVec3>) {
        let mut points = points.into_iter();
        while self.offset.is_none() {
            let Some(p) = points.next() else {
                return;
            };
            self.wait(p);
        }
        let o = self.offset.expect("settled just above");
        self.cloud.points.extend(points.map(|p| (p - o).as_vec3()));
    }

    /// Keeps a point until the offset is chosen.
    fn wait(&mut self, p: DVec3) {
        self.pending.push(p);
        self.finite_pending += p.is_finite() as usize;
        if self.finite_pending >= OFFSET_POINTS || self.pending.len() >= MAX_PENDING {
            self.settle();
        }
    }

    /// Chooses the offset and stores the points that waited for it.
    fn settle(&mut self) {
        let o = robust_origin(&self.pending);
        self.offset = Some(o);
        let pending = std::mem::take(&mut self.pending);
        self.cloud
            .points
            .extend(pending.iter().map(|&p| (p - o).as_vec3()));
    }

    #[inline]
    pub fn push_with(&mut self, p: DVec3, a: &PointAttributes) {
        self.push_all_with(&[(p, *a)]);
    }

    /// [`CloudBuilder::push_with`] for each of `points`, in order, a column at a time.
    pub fn push_all_with(&mut self, points: &[(DVec3, PointAttributes)]) {
        self.push_all(points.iter().map(|&(p, _)| p));
        let attributes = &mut self.cloud.attributes;
        if let Some(v) = &mut attributes.intensity {
            v.extend(points.iter().map(|(_, a)| a.intensity));
        }
        if let Some(v) = &mut attributes.colour {
            v.extend(points.iter().map(|(_, a)| a.colour));
        }
        if let Some(v) = &mut attributes.normals {
            v.extend(points.iter().map(|(_, a)| a.normal));
        }
    }

    pub fn len(&self) -> usize {
        self.cloud.points.len() + self.pending.len()
    }

    /// Makes room for about `total` points in all (no more than a file can plausibly hold).
    pub fn reserve(&mut self, total: usize) {
        let more = total.min(1 << 28).saturating_sub(self.len());
        self.cloud.points.reserve(more);
    }

    /// Something the user should know about the file, said with the result.
    pub fn note(&mut self, note: String) {
        self.cloud.notes.push(note);
    }

    /// The cloud, its intensities scaled to 0–1 over their own range.
    pub fn finish(mut self) -> Cloud {
        if self.offset.is_none() {
            self.settle();
        }
        self.cloud.offset = self.offset.unwrap_or_default();
        if let Some(v) = &mut self.cloud.attributes.intensity {
            let (lo, hi) = v
                .iter()
                .filter(|x| x.is_finite())
                .fold((f32::MAX, f32::MIN), |(l, h), &x| (l.min(x), h.max(x)));
            let span = if hi > lo { hi - lo } else { 1.0 };
            for x in v.iter_mut() {
                *x = if x.is_finite() && hi >= lo {
                    (*x - lo) / span
                } else {
                    0.0
                };
            }
        }
        self.cloud
    }
}

/// Counts the bytes a buffered reader hands out, for progress.
pub(crate) struct Counted<'a, R: BufRead> {
    pub inner: &'a mut R,
    pub bytes: u64,
}

impl<R: BufRead> Read for Counted<'_, R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.inner.read(buf)?;
        self.bytes += n as u64;
        Ok(n)
    }
}

impl<R: BufRead> BufRead for Counted<'_, R> {
    fn fill_buf(&mut self) -> std::io::Result<&[u8]> {
        self.inner.fill_buf()
    }
    fn consume(&mut self, amount: usize) {
        self.bytes += amount as u64;
        self.inner.consume(amount)
    }
}
