//! The lumen wall of the junction as three structured tubes (the aorta's end, the left and the
//! right daughter) glued along three arcs.
//!
//! The line through the bifurcation point along the binormal (perpendicular to the plane of
//! the three axes) pierces the lumen wall at two triple points, front and back. Three
//! half-planes through that line, each bisecting the angle between two neighbouring axes, cut
//! the lumen wall in three arcs from the front triple point to the back one. Each tube ends in
//! the two arcs of the half-planes on either side of its axis (its "roof"), so every arc is the
//! end ring of two tubes and the tubes share its vertices. With n rays around every tube, each
//! arc has n / 2 segments and the triple points sit on rays n / 4 and 3 n / 4, which is where
//! the aorta's sweep has them too (its normal points to the left daughter).
//!
//! Between its two end rings a tube's vertices are interpolated linearly along each ray and put
//! back on the surface along the surface normal ([`Lumen::project`]); where a daughter is
//! unaffected by the blend its rings are exact circles.

use crate::implicit::Lumen;
use glam::DVec3;
use rayon::prelude::*;

/// A lumen-wall vertex of the junction: a vertex of the aorta's joint ring (ray j), or a new
/// one (index into [`Grid::points`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Node {
    Joint(usize),
    New(usize),
}

/// A tube: rings of `n` nodes from its upstream end to its downstream end.
#[derive(Clone, Debug)]
pub struct Tube {
    pub rings: Vec<Vec<Node>>,
}

/// The lumen wall's grid: the new vertices (on the surface) and the three tubes, aorta first.
#[derive(Clone, Debug)]
pub struct Grid {
    pub points: Vec<DVec3>,
    /// The exact normal of each point on a straight iliac's circle (`None` elsewhere): the
    /// walls there are radial offsets, with no need to evaluate the lumen.
    pub exact_normals: Vec<Option<DVec3>>,
    pub tubes: [Tube; 3],
    /// The daughters' outlet frames: centre, e1, e2 (e1 x e2 = the daughter's direction); ring
    /// point j of the outlet ring is centre + r (cos 2 pi j / n e1 + sin 2 pi j / n e2).
    pub outlets: [(DVec3, DVec3, DVec3); 2],
}

/// Where the junction sits and how finely it is sampled.
#[derive(Clone, Debug)]
pub struct Layout {
    /// The bifurcation point (the aorta's axis at its end).
    pub point: DVec3,
    /// The aorta's flow direction, its section normal (towards the left daughter) and binormal.
    pub tangent: DVec3,
    pub normal: DVec3,
    pub binormal: DVec3,
    /// The daughters' unit directions, left then right.
    pub directions: [DVec3; 2],
    pub radii: [f64; 2],
    pub lengths: [f64; 2],
    /// Where each daughter becomes an exact circle: its arc length from the point.
    pub straight_from: [f64; 2],
    /// Rays around every tube (a multiple of 4).
    pub n: usize,
    /// Ring spacing along the tubes where they bend through the junction (about the spacing
    /// around, so the fillets' curvature is resolved both ways), and along the straight iliacs.
    pub spacing: f64,
    pub straight_spacing: f64,
}

/// How much an arc's turning counts against its length when its points are spaced (per radian,
/// in iliac radii).
const TURN_WEIGHT: f64 = 0.5;

/// Where the arcs' centre lies between the bifurcation point (0) and the carina (1).
const CENTRE_TOWARDS_CARINA: f64 = 0.5;

/// Why the grid could not be made.
#[derive(Clone, Debug, PartialEq)]
pub struct GridError(pub String);

impl Layout {
    fn ray_angle(&self, j: usize) -> f64 {
        std::f64::consts::TAU * j as f64 / self.n as f64
    }

    /// The half-plane directions bisecting aorta-left, left-right and right-aorta.
    fn bisectors(&self) -> [DVec3; 3] {
        let up = -self.tangent;
        let [l, r] = self.directions;
        [(up + l).normalize(), (l + r).normalize(), (r + up).normalize()]
    }

    /// Daughter i's outlet-frame axes: e1 = binormal x d, e2 = binormal.
    fn daughter_frame(&self, i: usize) -> (DVec3, DVec3) {
        let d = self.directions[i];
        (self.binormal.cross(d).normalize(), self.binormal)
    }

    /// The exact ring point of daughter i at arc length s, ray j.
    fn circle(&self, i: usize, s: f64, j: usize) -> DVec3 {
        let (e1, e2) = self.daughter_frame(i);
        let (sn, cs) = self.ray_angle(j).sin_cos();
        self.point + s * self.directions[i] + self.radii[i] * (cs * e1 + sn * e2)
    }
}

/// Builds the grid on `lumen`, given the aorta's joint ring (ray j's lumen-wall point).
pub fn build(lumen: &Lumen, layout: &Layout, joint: &[DVec3]) -> Result<Grid, GridError> {
    let n = layout.n;
    let q = n / 4;
    let reach = 4.0 * (lumen.scale + layout.lengths[0].max(layout.lengths[1]));
    let step = 0.05 * layout.radii[0].min(layout.radii[1]);
    let mut points = Vec::new();
    // The arcs are cast from a centre half-way from the point to the carina: the triple points
    // then sit at the foot of the grooves in front of and behind the carina, so the arc
    // between the daughters bridges the crotch across the flow and the grooves above belong
    // to the aorta's tube (cast from the point itself, that arc would run down the grooves,
    // along the tubes' own rays).
    let carina = lumen
        .exit(layout.point, layout.bisectors()[1], step, reach)
        .ok_or_else(|| GridError("the carina was not found between the daughters".into()))?;
    let centre = layout.point.lerp(carina, CENTRE_TOWARDS_CARINA);
    let exit = |dir: DVec3| {
        lumen
            .exit(centre, dir, step, reach)
            .ok_or_else(|| GridError(format!("the lumen wall was not found from the junction's centre along {dir}")))
    };
    let front = exit(layout.binormal)?;
    let back = exit(-layout.binormal)?;
    points.push(front);
    points.push(back);
    let (front, back) = (Node::New(0), Node::New(1));
    // Each arc from the front triple point to the back one, n / 2 segments of equal length.
    let mut arcs = Vec::new();
    for b in layout.bisectors() {
        let inner = arc(lumen, layout, centre, b, step, reach)?;
        let first = points.len();
        points.extend(inner);
        let mut nodes = vec![front];
        nodes.extend((first..points.len()).map(Node::New));
        nodes.push(back);
        arcs.push(nodes);
    }
    let [al, lr, ra] = [&arcs[0], &arcs[1], &arcs[2]];
    // Rays j in [q, 3q] run front to back through -normal, rays in [3q, 5q] back to front
    // through +normal (module docs).
    let roof = |first_half: &Vec<Node>, second_half_reversed: &Vec<Node>| -> Vec<Node> {
        (0..n)
            .map(|j| {
                let j = j % n;
                if (q..=3 * q).contains(&j) {
                    first_half[j - q]
                } else {
                    let i = (j + n - 3 * q) % n;
                    second_half_reversed[second_half_reversed.len() - 1 - i]
                }
            })
            .collect()
    };
    // The aorta's roof: ra front to back on [q, 3q], al back to front on [3q, 5q].
    let roof_a = roof(ra, al);
    let roof_l = roof(lr, al);
    // The right daughter's e1 faces the crotch: lr back to front on [3q, 5q], ra front to back.
    let roof_r = roof(ra, lr);
    let pos = |points: &Vec<DVec3>, nd: Node| match nd {
        Node::Joint(j) => joint[j],
        Node::New(i) => points[i],
    };
    // Aorta: joint ring to roof.
    let joint_ring: Vec<Node> = (0..n).map(Node::Joint).collect();
    let aorta = blend_tube(lumen, layout, &mut points, &joint_ring, &roof_a, &pos)?;
    let mut daughters = Vec::new();
    let mut outlets = Vec::new();
    let mut circles = Vec::new();
    for (i, roof) in [roof_l, roof_r].into_iter().enumerate() {
        let s1 = layout.straight_from[i];
        let first = points.len();
        points.extend((0..n).map(|j| layout.circle(i, s1, j)));
        circles.push((first, i));
        let straight: Vec<Node> = (first..first + n).map(Node::New).collect();
        let mut tube = blend_tube(lumen, layout, &mut points, &roof, &straight, &pos)?;
        let rest = layout.lengths[i] - s1;
        let m = (rest / layout.straight_spacing).ceil().max(1.0) as usize;
        for k in 1..=m {
            let s = s1 + rest * k as f64 / m as f64;
            let first = points.len();
            points.extend((0..n).map(|j| layout.circle(i, s, j)));
            circles.push((first, i));
            tube.rings.push((first..first + n).map(Node::New).collect());
        }
        let (e1, e2) = layout.daughter_frame(i);
        outlets.push((layout.point + layout.lengths[i] * layout.directions[i], e1, e2));
        daughters.push(tube);
    }
    let [l, r]: [Tube; 2] = daughters.try_into().map_err(|_| GridError("two daughters".into()))?;
    let mut exact_normals = vec![None; points.len()];
    for (first, i) in circles {
        let (e1, e2) = layout.daughter_frame(i);
        for j in 0..n {
            let (sn, cs) = layout.ray_angle(j).sin_cos();
            exact_normals[first + j] = Some(cs * e1 + sn * e2);
        }
    }
    Ok(Grid { points, exact_normals, tubes: [aorta, l, r], outlets: [outlets[0], outlets[1]] })
}

/// The interior points of the arc in the half-plane of unit direction `b`: rays from the
/// junction's centre at angles psi in (0, pi) from the binormal, resampled to equal steps of
/// length plus turning.
fn arc(
    lumen: &Lumen,
    layout: &Layout,
    centre: DVec3,
    b: DVec3,
    step: f64,
    reach: f64,
) -> Result<Vec<DVec3>, GridError> {
    let p = layout.n / 2;
    let at = |psi: f64| {
        let (s, c) = f64::sin_cos(psi);
        lumen
            .exit(centre, c * layout.binormal + s * b, step, reach)
            .ok_or_else(|| GridError(format!("the lumen wall was not found in the half-plane along {b}")))
    };
    // A dense polyline first (8 samples per segment), then equal chord lengths along it.
    let dense = 8 * p;
    let psis: Vec<f64> = (0..=dense).map(|i| std::f64::consts::PI * i as f64 / dense as f64).collect();
    let pts = psis.iter().map(|&s| at(s)).collect::<Result<Vec<_>, _>>()?;
    // Equal steps of length plus turning (times the smaller iliac radius), so the arc's points
    // crowd where it turns sharply (the carina's apex between narrowly diverging daughters).
    let bend = TURN_WEIGHT * layout.radii[0].min(layout.radii[1]);
    let mut cum = vec![0.0];
    for (i, w) in pts.windows(2).enumerate() {
        let turn = if i == 0 { 0.0 } else { (pts[i] - pts[i - 1]).angle_between(w[1] - w[0]) };
        cum.push(cum[cum.len() - 1] + (w[1] - w[0]).length() + bend * turn);
    }
    let total = cum[dense];
    let mut out = Vec::with_capacity(p - 1);
    let mut seg = 0;
    for i in 1..p {
        let target = total * i as f64 / p as f64;
        while cum[seg + 1] < target {
            seg += 1;
        }
        let f = (target - cum[seg]) / (cum[seg + 1] - cum[seg]);
        out.push(at(psis[seg] + f * (psis[seg + 1] - psis[seg]))?);
    }
    Ok(out)
}

/// A tube from ring `from` to ring `to` (both given): interior rings by linear interpolation
/// along each ray, projected onto the surface, as many as the longest ray needs at
/// `layout.spacing`.
fn blend_tube(
    lumen: &Lumen,
    layout: &Layout,
    points: &mut Vec<DVec3>,
    from: &[Node],
    to: &[Node],
    pos: &dyn Fn(&Vec<DVec3>, Node) -> DVec3,
) -> Result<Tube, GridError> {
    let n = layout.n;
    let a: Vec<DVec3> = from.iter().map(|&nd| pos(points, nd)).collect();
    let b: Vec<DVec3> = to.iter().map(|&nd| pos(points, nd)).collect();
    let longest = a.iter().zip(&b).map(|(p, q)| (*q - *p).length()).fold(0.0, f64::max);
    let m = (longest / layout.spacing).ceil().max(1.0) as usize;
    let reach = lumen.scale;
    // Every interior point at once (rings 1..m, rays in order), each projected on its own.
    let projected: Vec<Result<DVec3, GridError>> = (n..m * n)
        .into_par_iter()
        .map(|i| {
            let guess = a[i % n].lerp(b[i % n], (i / n) as f64 / m as f64);
            lumen.project(guess, reach).ok_or_else(|| {
                GridError(format!("a point between the junction's rings ({guess}) has no nearby lumen wall"))
            })
        })
        .collect();
    let mut rings = vec![from.to_vec()];
    for ring in projected.chunks(n) {
        let first = points.len();
        for p in ring {
            points.push(p.clone()?);
        }
        rings.push((first..first + n).map(Node::New).collect());
    }
    rings.push(to.to_vec());
    Ok(Tube { rings })
}
