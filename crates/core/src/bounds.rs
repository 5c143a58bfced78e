//! Axis-aligned boxes for broad phases (the self-intersection finder's tree and the csg crate's).

use glam::DVec3;

/// Closed axis-aligned box. The bounds are exact minima and maxima of input coordinates and the
/// overlap test compares them with `<=`, so boxes of triangles that merely touch still overlap
/// and the broad phase never drops a touching pair.
#[derive(Clone, Copy, Debug)]
pub struct Aabb {
    pub lo: DVec3,
    pub hi: DVec3,
}

impl Aabb {
    pub fn of(points: &[DVec3]) -> Aabb {
        let mut b = Aabb { lo: points[0], hi: points[0] };
        for p in &points[1..] {
            b.lo = b.lo.min(*p);
            b.hi = b.hi.max(*p);
        }
        b
    }

    pub fn union(self, o: Aabb) -> Aabb {
        Aabb { lo: self.lo.min(o.lo), hi: self.hi.max(o.hi) }
    }

    /// Sum of the side lengths: a size measure that only orders nodes for splitting.
    pub fn extent_sum(&self) -> f64 {
        let d = self.hi - self.lo;
        d.x + d.y + d.z
    }

    pub fn overlaps(&self, o: &Aabb) -> bool {
        self.lo.x <= o.hi.x
            && o.lo.x <= self.hi.x
            && self.lo.y <= o.hi.y
            && o.lo.y <= self.hi.y
            && self.lo.z <= o.hi.z
            && o.lo.z <= self.hi.z
    }
}
