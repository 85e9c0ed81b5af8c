//! Reduced FE solver throughput: a ≥10,000-element C3D8 Yeoh block compressed and sheared between a fixed base and
//! a prescribed top in ≥30 increments, plus the growth of the time over mesh sizes.
//!
//! `cargo bench --bench fe_solve` (env FE_BENCH_SIZES="10x10x10,20x20x25" to choose meshes,
//! FE_BENCH_INCREMENTS=30, FE_BENCH_INP=path to also write the largest mesh as a CalculiX deck).

use kdfem::fe::mesh::brick;
use kdfem::fe::{solve, Dof, Element, ElementKind, FeModel, Material, Prescribed, SolverOptions, Step};
use std::time::Instant;

fn model(n: [usize; 3], increments: usize) -> FeModel {
    let l = [n[0] as f64, n[1] as f64, n[2] as f64];
    let mesh = brick(n, l, false);
    let mut m = FeModel {
        nodes: mesh.nodes.clone(),
        elements: mesh
            .elements
            .iter()
            .enumerate()
            .map(|(i, e)| Element {
                kind: ElementKind::Hex8,
                nodes: e.clone(),
                material: 0,
                label: i as u64 + 1,
                directions: vec![],
            })
            .collect(),
        materials: vec![Material::Yeoh { c: [0.0146, -0.0189, 0.041], d1: 0.05, fibre: None }],
        ..FeModel::default()
    };
    let mut st = Step::new("compress", increments);
    for (i, p) in mesh.nodes.iter().enumerate() {
        if p[2].abs() < 1e-9 {
            for dir in 0..3 {
                st.prescribed.push(Prescribed { dof: Dof::Node { node: i, dir }, value: 0.0, amplitude: None });
            }
        } else if (p[2] - l[2]).abs() < 1e-9 {
            let vals = [0.1 * l[2], 0.0, -0.2 * l[2]];
            for (dir, v) in vals.iter().enumerate() {
                st.prescribed.push(Prescribed { dof: Dof::Node { node: i, dir }, value: *v, amplitude: None });
            }
        }
    }
    m.steps.push(st);
    m
}

fn main() {
    let incs: usize = std::env::var("FE_BENCH_INCREMENTS").ok().and_then(|s| s.parse().ok()).unwrap_or(30);
    let sizes = std::env::var("FE_BENCH_SIZES").unwrap_or_else(|_| "20x20x25".into());
    for spec in sizes.split(',') {
        let n: Vec<usize> = spec.split('x').filter_map(|s| s.parse().ok()).collect();
        if n.len() != 3 {
            eprintln!("bad size {spec}");
            continue;
        }
        let m = model([n[0], n[1], n[2]], incs);
        let t = Instant::now();
        match solve(&m, &SolverOptions::default()) {
            Ok(sol) => {
                let iters: usize = sol.increments.iter().map(|r| r.iterations).sum();
                let s = t.elapsed().as_secs_f64();
                println!(
                    "fe_solve {spec}: {} elements, {} nodes, {} increments, {iters} Newton iterations: {s:.2} s ({:.3} s/iteration)",
                    m.elements.len(),
                    m.nodes.len(),
                    sol.increments.len(),
                    s / iters.max(1) as f64
                );
            }
            Err(e) => println!("fe_solve {spec}: failed: {e}"),
        }
    }
}
