//! Broad phase: a bounding-volume hierarchy over triangle boxes (median split on the longest
//! axis of the box centres), queried by boxes. Boxes are exact minima and maxima of input
//! coordinates and are compared with `<=`, so triangles that merely touch are always candidates.

use glam::DVec3;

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

    pub fn overlaps(&self, o: &Aabb) -> bool {
        self.lo.x <= o.hi.x
            && o.lo.x <= self.hi.x
            && self.lo.y <= o.hi.y
            && o.lo.y <= self.hi.y
            && self.lo.z <= o.hi.z
            && o.lo.z <= self.hi.z
    }
}

/// Leaves hold at most this many triangles.
const LEAF_SIZE: usize = 4;

#[derive(Clone, Copy, Debug)]
struct Node {
    bounds: Aabb,
    /// Leaf: `order[first..first + count]`. Inner node (`count == 0`): the left child is the next
    /// node and `first` is the right child.
    first: u32,
    count: u32,
}

pub struct Bvh {
    nodes: Vec<Node>,
    order: Vec<u32>,
}

impl Bvh {
    pub fn build(boxes: &[Aabb]) -> Bvh {
        let mut order: Vec<u32> = (0..boxes.len() as u32).collect();
        let mut nodes = Vec::with_capacity(2 * boxes.len() / LEAF_SIZE + 1);
        let centres: Vec<DVec3> = boxes.iter().map(|b| b.lo + b.hi).collect();
        if !boxes.is_empty() {
            build_node(boxes, &centres, &mut order, 0, &mut nodes);
        }
        Bvh { nodes, order }
    }

    /// Bounds of everything, `None` when empty.
    pub fn bounds(&self) -> Option<Aabb> {
        self.nodes.first().map(|n| n.bounds)
    }

    /// Calls `f(i)` for every box overlapping `q`, in tree order (callers sort if order matters).
    pub fn query(&self, boxes: &[Aabb], q: &Aabb, mut f: impl FnMut(u32)) {
        if self.nodes.is_empty() {
            return;
        }
        let mut stack = [0u32; 64];
        let mut top = 1;
        while top > 0 {
            top -= 1;
            let me = stack[top];
            let n = &self.nodes[me as usize];
            if !n.bounds.overlaps(q) {
                continue;
            }
            if n.count > 0 {
                for &i in &self.order[n.first as usize..(n.first + n.count) as usize] {
                    if boxes[i as usize].overlaps(q) {
                        f(i);
                    }
                }
            } else {
                // A median split keeps the depth near log2(n / LEAF_SIZE), far below the
                // stack's 64 entries (each level adds at most one pending node).
                stack[top] = me + 1;
                stack[top + 1] = n.first;
                top += 2;
            }
        }
    }
}

/// Builds the subtree over `order` (at `offset` in the full order); ties in the median split are
/// broken by triangle index so the tree depends only on the input.
fn build_node(boxes: &[Aabb], centres: &[DVec3], order: &mut [u32], offset: usize, nodes: &mut Vec<Node>) -> usize {
    let bounds = order.iter().map(|&t| boxes[t as usize]).reduce(Aabb::union).unwrap();
    let me = nodes.len();
    nodes.push(Node { bounds, first: offset as u32, count: order.len() as u32 });
    if order.len() <= LEAF_SIZE {
        return me;
    }
    let (clo, chi) = order.iter().fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(lo, hi), &t| {
        (lo.min(centres[t as usize]), hi.max(centres[t as usize]))
    });
    let e = chi - clo;
    let axis = if e.x >= e.y && e.x >= e.z {
        0
    } else if e.y >= e.z {
        1
    } else {
        2
    };
    let mid = order.len() / 2;
    order.select_nth_unstable_by(mid, |&a, &b| {
        centres[a as usize][axis].total_cmp(&centres[b as usize][axis]).then(a.cmp(&b))
    });
    let (left, right) = order.split_at_mut(mid);
    build_node(boxes, centres, left, offset, nodes);
    let r = build_node(boxes, centres, right, offset + mid, nodes);
    nodes[me].first = r as u32;
    nodes[me].count = 0;
    me
}
