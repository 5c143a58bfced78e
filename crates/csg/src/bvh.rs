//! Broad phase: a bounding-volume hierarchy over triangle boxes, queried by boxes. Boxes are
//! exact minima and maxima of input coordinates and are compared with `<=`, so triangles that
//! merely touch are always candidates.
//!
//! The tree is a linear BVH (Lauterbach et al. 2009): the boxes are sorted along a Morton
//! (Z-order) curve of their centres, runs of `LEAF_SIZE` consecutive boxes are the leaves, and
//! each level above joins pairs of neighbours, so the tree is implicit (no child pointers) and
//! every step is a parallel sort or a parallel map. A median-split tree built top-down queried
//! about as fast but took longer to build than the whole narrow phase on 256 x 256 tubes.

pub use aneumesh_core::bounds::Aabb;
use glam::DVec3;
use rayon::prelude::*;

/// Leaves hold at most this many triangles.
const LEAF_SIZE: usize = 4;

pub struct Bvh {
    /// Triangle ids in Morton order of their box centres.
    order: Vec<u32>,
    /// `levels[0][i]` bounds leaf i (`order[i * LEAF_SIZE..]`, up to `LEAF_SIZE` entries);
    /// `levels[k + 1][i]` bounds `levels[k][2 i]` and `levels[k][2 i + 1]`. The last level has one
    /// box, the bounds of everything.
    levels: Vec<Vec<Aabb>>,
}

/// Spreads the low 21 bits of `x` to every third bit of a u64.
fn spread(x: u64) -> u64 {
    let mut x = x & 0x1f_ffff;
    x = (x | x << 32) & 0x1f_0000_0000_ffff;
    x = (x | x << 16) & 0x1f_0000_ff00_00ff;
    x = (x | x << 8) & 0x100f_00f0_0f00_f00f;
    x = (x | x << 4) & 0x10c3_0c30_c30c_30c3;
    x = (x | x << 2) & 0x1249_2492_4924_9249;
    x
}

impl Bvh {
    /// The tree over the boxes whose ids are `ids` (any subset of `boxes`, in any order); the
    /// result depends only on the boxes and ids, not on the number of threads (ties in the
    /// Morton order are broken by id).
    pub fn build(boxes: &[Aabb], ids: Vec<u32>) -> Bvh {
        if ids.is_empty() {
            return Bvh { order: ids, levels: Vec::new() };
        }
        let centre = |i: u32| boxes[i as usize].lo + boxes[i as usize].hi;
        let (lo, hi) = ids
            .par_iter()
            .map(|&i| (centre(i), centre(i)))
            .reduce(|| (DVec3::INFINITY, DVec3::NEG_INFINITY), |x, y| (x.0.min(y.0), x.1.max(y.1)));
        let scale = DVec3::splat((1u64 << 21) as f64 - 1.0) / (hi - lo).max(DVec3::splat(f64::MIN_POSITIVE));
        let mut keyed: Vec<(u64, u32)> = ids
            .par_iter()
            .map(|&i| {
                let q = ((centre(i) - lo) * scale).max(DVec3::ZERO);
                ((spread(q.x as u64) << 2) | (spread(q.y as u64) << 1) | spread(q.z as u64), i)
            })
            .collect();
        keyed.par_sort_unstable();
        let order: Vec<u32> = keyed.into_iter().map(|(_, i)| i).collect();
        let leaves: Vec<Aabb> = order
            .par_chunks(LEAF_SIZE)
            .map(|c| c.iter().map(|&i| boxes[i as usize]).reduce(Aabb::union).unwrap())
            .collect();
        let mut levels = vec![leaves];
        while levels.last().unwrap().len() > 1 {
            let up: Vec<Aabb> =
                levels.last().unwrap().par_chunks(2).map(|c| c.iter().copied().reduce(Aabb::union).unwrap()).collect();
            levels.push(up);
        }
        Bvh { order, levels }
    }

    /// Bounds of everything, `None` when empty.
    pub fn bounds(&self) -> Option<Aabb> {
        self.levels.last().map(|l| l[0])
    }

    /// Calls `f(i)` for every box overlapping `q`, in tree order (callers sort if order matters).
    pub fn query(&self, boxes: &[Aabb], q: &Aabb, mut f: impl FnMut(u32)) {
        let Some(top) = self.levels.len().checked_sub(1) else {
            return;
        };
        // (level, index) of pending nodes; each level adds at most one pending sibling, and
        // there are at most 64 levels for any number of boxes that fits in memory.
        let mut stack = [(0u8, 0u32); 128];
        stack[0] = (top as u8, 0);
        let mut n = 1;
        while n > 0 {
            n -= 1;
            let (level, i) = stack[n];
            if !self.levels[level as usize][i as usize].overlaps(q) {
                continue;
            }
            if level == 0 {
                let start = i as usize * LEAF_SIZE;
                for &t in &self.order[start..(start + LEAF_SIZE).min(self.order.len())] {
                    if boxes[t as usize].overlaps(q) {
                        f(t);
                    }
                }
            } else {
                let below = &self.levels[level as usize - 1];
                for c in [2 * i + 1, 2 * i] {
                    if (c as usize) < below.len() {
                        stack[n] = (level - 1, c);
                        n += 1;
                    }
                }
            }
        }
    }
}
