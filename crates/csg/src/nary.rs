//! Unions and intersections of many solids at once, in near-linear time.
//!
//! A left-to-right chain `((a + b) + c) + ...` costs each step the size of everything before
//! it, so n terms cost O(n^2) (0.9 s per term on small tubes at 2000 terms). Here instead:
//!
//! - **Union**: the operands are grouped by their boxes (widened past the snap band) into
//!   connected groups, by a sweep over the boxes sorted on x. Groups are disjoint solids, so
//!   their union is their concatenation, no boolean at all. Inside a group the operands (in
//!   their given order) are unioned as a balanced tree, level by level, each level's pairs in
//!   parallel; a pair whose boxes are apart is concatenated as well.
//! - **Intersection**: empty at once when the operands' boxes have no common point; otherwise a
//!   balanced tree, stopping at the first empty result.
//!
//! Two operands are one boolean, exactly as [`crate::boolean_trusted`] computes it, and three
//! whose boxes all meet are `(a op b) op c` as before; only longer runs are associated
//! differently, which gives the same solid. Operands must be free of self-intersections (they
//! are not searched, as in [`crate::boolean_trusted`]).

use crate::{boolean_trusted, merge_distance, CsgError, Op};
use aneumesh_core::TriMesh;
use glam::DVec3;
use rayon::prelude::*;

/// A box, widened.
type Box3 = (DVec3, DVec3);

fn overlap(a: &Box3, b: &Box3) -> bool {
    a.0.cmple(b.1).all() && b.0.cmple(a.1).all()
}

/// Each operand's box, widened by four snap distances of the largest coordinate of all.
fn widened_boxes(solids: &[TriMesh]) -> Vec<Box3> {
    let bounds: Vec<Box3> = solids.iter().map(|m| m.bounds().expect("operands are not empty")).collect();
    let scale = bounds.iter().map(|(lo, hi)| lo.abs().max(hi.abs()).max_element()).fold(f64::MIN_POSITIVE, f64::max);
    let margin = DVec3::splat(4.0 * merge_distance() * scale);
    bounds.into_iter().map(|(lo, hi)| (lo - margin, hi + margin)).collect()
}

/// Appends `b` to `a`: the union of two solids that do not meet.
fn concat(mut a: TriMesh, b: &TriMesh) -> TriMesh {
    let offset = a.positions.len() as u32;
    a.positions.extend_from_slice(&b.positions);
    a.triangles.extend(b.triangles.iter().map(|t| t.map(|v| v + offset)));
    a.face_ids.extend_from_slice(&b.face_ids);
    a
}

/// The union of `solids` (see the module doc). Empty operands are the empty solid.
pub fn union_all(solids: Vec<TriMesh>) -> Result<TriMesh, CsgError> {
    let solids: Vec<TriMesh> = solids.into_iter().filter(|m| !m.triangles.is_empty()).collect();
    match solids.len() {
        0 => return Ok(TriMesh::new()),
        1 => return Ok(solids.into_iter().next().expect("one operand")),
        2 => return Ok(boolean_trusted(&solids[0], &solids[1], Op::Union)?.mesh),
        _ => {}
    }
    let boxes = widened_boxes(&solids);
    // Connected groups of overlapping boxes: union-find over the pairs a sweep along x finds.
    let mut parent: Vec<usize> = (0..solids.len()).collect();
    fn find(p: &mut [usize], mut x: usize) -> usize {
        while p[x] != x {
            p[x] = p[p[x]];
            x = p[x];
        }
        x
    }
    let mut order: Vec<usize> = (0..solids.len()).collect();
    order.sort_by(|&i, &j| boxes[i].0.x.total_cmp(&boxes[j].0.x).then(i.cmp(&j)));
    for (k, &i) in order.iter().enumerate() {
        for &j in &order[k + 1..] {
            if boxes[j].0.x > boxes[i].1.x {
                break;
            }
            if overlap(&boxes[i], &boxes[j]) {
                let (ri, rj) = (find(&mut parent, i), find(&mut parent, j));
                parent[ri.max(rj)] = ri.min(rj);
            }
        }
    }
    // Groups in the order of their first operand, operands in their given order.
    let mut groups: Vec<Vec<usize>> = Vec::new();
    let mut group_of = vec![usize::MAX; solids.len()];
    for i in 0..solids.len() {
        let r = find(&mut parent, i);
        if group_of[r] == usize::MAX {
            group_of[r] = groups.len();
            groups.push(Vec::new());
        }
        groups[group_of[r]].push(i);
    }
    let mut solids: Vec<Option<TriMesh>> = solids.into_iter().map(Some).collect();
    let groups: Vec<Vec<(TriMesh, Box3)>> = groups
        .into_iter()
        .map(|g| g.into_iter().map(|i| (solids[i].take().expect("each operand once"), boxes[i])).collect())
        .collect();
    let unions = groups.into_par_iter().map(balanced_union).collect::<Result<Vec<_>, _>>()?;
    Ok(unions.into_iter().reduce(|a, b| concat(a, &b)).unwrap_or_default())
}

/// One level of a balanced tree: neighbours in pairs, the last alone when the count is odd.
fn pair_up<T>(level: Vec<T>) -> Vec<Vec<T>> {
    let mut pairs = Vec::with_capacity(level.len().div_ceil(2));
    let mut it = level.into_iter();
    while let Some(a) = it.next() {
        pairs.push(std::iter::once(a).chain(it.next()).collect());
    }
    pairs
}

/// The union of one group, as a balanced tree, level by level.
fn balanced_union(mut level: Vec<(TriMesh, Box3)>) -> Result<TriMesh, CsgError> {
    while level.len() > 1 {
        level = pair_up(level)
            .into_par_iter()
            .map(|mut pair| {
                let Some((b, bb)) = pair.pop() else { unreachable!("pairs are not empty") };
                let Some((a, ab)) = pair.pop() else { return Ok((b, bb)) };
                let joined = (ab.0.min(bb.0), ab.1.max(bb.1));
                let mesh = if overlap(&ab, &bb) { boolean_trusted(&a, &b, Op::Union)?.mesh } else { concat(a, &b) };
                Ok((mesh, joined))
            })
            .collect::<Result<Vec<_>, CsgError>>()?;
    }
    Ok(level.pop().map(|(m, _)| m).unwrap_or_default())
}

/// The intersection of `solids` (see the module doc). An empty operand makes it empty.
pub fn intersect_all(solids: Vec<TriMesh>) -> Result<TriMesh, CsgError> {
    if solids.is_empty() || solids.iter().any(|m| m.triangles.is_empty()) {
        return Ok(TriMesh::new());
    }
    match solids.len() {
        1 => return Ok(solids.into_iter().next().expect("one operand")),
        2 => return Ok(boolean_trusted(&solids[0], &solids[1], Op::Intersection)?.mesh),
        _ => {}
    }
    let boxes = widened_boxes(&solids);
    let common = boxes.iter().copied().reduce(|a, b| (a.0.max(b.0), a.1.min(b.1))).expect("operands");
    if !common.0.cmple(common.1).all() {
        return Ok(TriMesh::new());
    }
    let mut level = solids;
    while level.len() > 1 {
        level = pair_up(level)
            .into_par_iter()
            .map(|mut pair| {
                let Some(b) = pair.pop() else { unreachable!("pairs are not empty") };
                let Some(a) = pair.pop() else { return Ok(b) };
                Ok(boolean_trusted(&a, &b, Op::Intersection)?.mesh)
            })
            .collect::<Result<Vec<_>, CsgError>>()?;
        if level.iter().any(|m| m.triangles.is_empty()) {
            return Ok(TriMesh::new());
        }
    }
    Ok(level.pop().unwrap_or_default())
}
