//! Times the self-intersection search against the boolean on two binary or ASCII STL files:
//! `cargo run --release -p csg --example selfcheck_timing -- A.stl B.stl`.
use aneumesh_core::TriMesh;
use glam::DVec3;
use std::time::Instant;

fn read_ascii(path: &str) -> TriMesh {
    let text = std::fs::read_to_string(path).expect("an ASCII STL");
    let mut m = TriMesh::new();
    let mut index = std::collections::HashMap::new();
    let mut corners = Vec::new();
    for line in text.lines() {
        let mut it = line.split_whitespace();
        if it.next() != Some("vertex") {
            continue;
        }
        let v: Vec<f64> = it.map(|x| x.parse().unwrap()).collect();
        let p = DVec3::new(v[0], v[1], v[2]);
        let key = [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()];
        let id = *index.entry(key).or_insert_with(|| {
            m.positions.push(p);
            m.positions.len() as u32 - 1
        });
        corners.push(id);
        if corners.len() == 3 {
            m.push_triangle([corners[0], corners[1], corners[2]], 0);
            corners.clear();
        }
    }
    m
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let (a, b) = (read_ascii(&args[1]), read_ascii(&args[2]));
    for _ in 0..3 {
        let t = Instant::now();
        let sa = csg::self_intersection(&a, None);
        let ta = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let sb = csg::self_intersection(&b, None);
        let tb = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let r = csg::boolean_trusted(&a, &b, csg::Op::Union).unwrap();
        let tu = t.elapsed().as_secs_f64();
        println!(
            "A {} triangles: self-check {ta:.3} s ({sa:?}); B {} triangles: {tb:.3} s ({sb:?}); union without checks {tu:.3} s ({} triangles)",
            a.triangles.len(),
            b.triangles.len(),
            r.mesh.triangles.len()
        );
    }
}
