//! NSGA-II on the ZDT problems (Zitzler, Deb and Thiele 2000): the final front's
//! generational distance to the true front, with a fixed seed and budget.
//!
//! Generational distance here is the mean, over the final population's first
//! front, of the Euclidean distance to the true front, sampled at 20001 points.

use netcast_study::nsga2::{self, Evaluation, Settings};

const N: usize = 30;

fn zdt(x: &[f64], concave: bool) -> Vec<f64> {
    let f1 = x[0];
    let g = 1.0 + 9.0 * x[1..].iter().sum::<f64>() / (x.len() - 1) as f64;
    let r = f1 / g;
    let f2 = g * if concave { 1.0 - r * r } else { 1.0 - r.sqrt() };
    vec![f1, f2]
}

fn true_front(concave: bool) -> Vec<(f64, f64)> {
    (0..=20000)
        .map(|i| {
            let f1 = i as f64 / 20000.0;
            (f1, if concave { 1.0 - f1 * f1 } else { 1.0 - f1.sqrt() })
        })
        .collect()
}

/// Runs NSGA-II on ZDT1 (convex) or ZDT2 (concave): (GD, spread of f1, front size).
fn solve(concave: bool, seed: u64) -> (f64, f64, f64, usize) {
    let s = Settings { population: 100, generations: 250, seed, ..Settings::default() };
    let bounds = vec![(0.0, 1.0); N];
    let out = nsga2::run(&bounds, &s, |_, xs| {
        Ok::<_, ()>(xs.iter().map(|x| Evaluation { objectives: zdt(x, concave), violation: 0.0 }).collect())
    })
    .unwrap();
    assert_eq!(out.evaluated.len(), 100 * 250);
    let front: Vec<&nsga2::Individual> = out.population.iter().filter(|i| i.rank == 0).collect();
    let truth = true_front(concave);
    let gd = front
        .iter()
        .map(|i| {
            let (a, b) = (i.eval.objectives[0], i.eval.objectives[1]);
            truth.iter().map(|&(p, q)| ((a - p).powi(2) + (b - q).powi(2)).sqrt()).fold(f64::INFINITY, f64::min)
        })
        .sum::<f64>()
        / front.len() as f64;
    let lo = front.iter().map(|i| i.eval.objectives[0]).fold(f64::INFINITY, f64::min);
    let hi = front.iter().map(|i| i.eval.objectives[0]).fold(f64::NEG_INFINITY, f64::max);
    (gd, lo, hi, front.len())
}

#[test]
fn zdt1_converges_to_the_convex_front() {
    let (gd, lo, hi, n) = solve(false, 1);
    eprintln!("ZDT1: GD {gd:.3e}, f1 in [{lo:.4}, {hi:.4}], {n} points");
    assert!(gd < 2e-3, "ZDT1 generational distance {gd}");
    assert!(lo < 0.01 && hi > 0.99, "ZDT1 front covers f1 in [{lo}, {hi}]");
    assert_eq!(n, 100);
}

#[test]
fn zdt2_converges_to_the_concave_front() {
    let (gd, lo, hi, n) = solve(true, 1);
    eprintln!("ZDT2: GD {gd:.3e}, f1 in [{lo:.4}, {hi:.4}], {n} points");
    assert!(gd < 2e-3, "ZDT2 generational distance {gd}");
    assert!(lo < 0.01 && hi > 0.99, "ZDT2 front covers f1 in [{lo}, {hi}]");
    assert_eq!(n, 100);
}

#[test]
fn same_seed_same_search() {
    let run = |seed| {
        let s = Settings { population: 20, generations: 10, seed, ..Settings::default() };
        let out = nsga2::run(&[(0.0, 1.0); 5], &s, |_, xs| {
            Ok::<_, ()>(xs.iter().map(|x| Evaluation { objectives: zdt(x, false), violation: 0.0 }).collect())
        })
        .unwrap();
        out.evaluated.iter().map(|i| i.x.clone()).collect::<Vec<_>>()
    };
    assert_eq!(run(4), run(4));
    assert_ne!(run(4), run(5));
}

#[test]
fn constraints_and_failures_are_avoided() {
    // Minimise (x0, 1 - x0) subject to x0 >= 0.6; points with x1 > 0.8 "fail".
    let s = Settings { population: 40, generations: 40, seed: 2, ..Settings::default() };
    let out = nsga2::run(&[(0.0, 1.0), (0.0, 1.0)], &s, |_, xs| {
        Ok::<_, ()>(
            xs.iter()
                .map(|x| {
                    if x[1] > 0.8 {
                        Evaluation::failed(2)
                    } else {
                        Evaluation { objectives: vec![x[0], 1.0 - x[0] + x[1]], violation: (0.6 - x[0]).max(0.0) }
                    }
                })
                .collect(),
        )
    })
    .unwrap();
    let front: Vec<_> = out.population.iter().filter(|i| i.rank == 0).collect();
    assert!(front.iter().all(|i| i.eval.feasible() && i.x[0] >= 0.6 && i.x[1] <= 0.8));
    let lo = front.iter().map(|i| i.x[0]).fold(f64::INFINITY, f64::min);
    assert!(lo < 0.61, "the front reaches the constraint boundary: {lo}");
}
