//! Sobol indices from a Saltelli sample (issue 11): the estimator against the
//! Ishigami function's closed-form indices, and a Saltelli sweep of the simulator.

use netcast_study::sensitivity::{saltelli_points, sobol_indices};
use netcast_study::{run_sweep, LoadedPlan, Options};
use std::f64::consts::PI;

/// Ishigami and Homma (1990): f = sin x1 + a sin^2 x2 + b x3^4 sin x1 on [-pi, pi]^3.
fn ishigami(x: &[f64]) -> f64 {
    let (a, b) = (7.0, 0.1);
    x[0].sin() + a * x[1].sin().powi(2) + b * x[2].powi(4) * x[0].sin()
}

/// Its closed-form first-order and total indices (Sobol' and Levitan 1999).
fn ishigami_indices() -> ([f64; 3], [f64; 3]) {
    let (a, b) = (7.0f64, 0.1f64);
    let v1 = 0.5 * (1.0 + b * PI.powi(4) / 5.0).powi(2);
    let v2 = a * a / 8.0;
    let v13 = b * b * PI.powi(8) * (1.0 / 18.0 - 1.0 / 50.0);
    let v = v1 + v2 + v13;
    ([v1 / v, v2 / v, 0.0], [(v1 + v13) / v, v2 / v, v13 / v])
}

#[test]
fn saltelli_estimator_recovers_the_ishigami_indices() {
    let (first, total) = ishigami_indices();
    // The published values, to four figures: the closed form above is right.
    assert!((first[0] - 0.3139).abs() < 1e-4 && (first[1] - 0.4424).abs() < 1e-4);
    assert!((total[0] - 0.5576).abs() < 1e-4 && (total[2] - 0.2437).abs() < 1e-4);
    let n = 8192;
    let points = saltelli_points(n, 3).unwrap();
    let f: Vec<f64> =
        points.iter().map(|u| ishigami(&u.iter().map(|x| -PI + 2.0 * PI * x).collect::<Vec<_>>())).collect();
    let (ix, groups) = sobol_indices(&f, 3, 1);
    assert_eq!(groups, n);
    for i in 0..3 {
        assert!((ix[i].first - first[i]).abs() < 0.01, "S{} = {} against {}", i + 1, ix[i].first, first[i]);
        assert!((ix[i].total - total[i]).abs() < 0.01, "ST{} = {} against {}", i + 1, ix[i].total, total[i]);
        // The 95 % intervals cover the truth and are honest in width.
        assert!(
            ix[i].first_ci[0] <= first[i] + 0.005 && first[i] - 0.005 <= ix[i].first_ci[1],
            "S{} {:?}",
            i + 1,
            ix[i]
        );
        assert!(
            ix[i].total_ci[0] <= total[i] + 0.005 && total[i] - 0.005 <= ix[i].total_ci[1],
            "ST{} {:?}",
            i + 1,
            ix[i]
        );
        assert!(ix[i].first_ci[1] - ix[i].first_ci[0] < 0.1);
    }
    // Fewer base points: a wider interval (the bootstrap sees the sample size).
    let f_small: Vec<f64> = f[..256 * 5].to_vec();
    let (small, _) = sobol_indices(&f_small, 3, 1);
    assert!(small[1].first_ci[1] - small[1].first_ci[0] > ix[1].first_ci[1] - ix[1].first_ci[0]);
    // A failed run drops its group only.
    let mut g = f.clone();
    g[7] = f64::NAN;
    assert_eq!(sobol_indices(&g, 3, 1).1, n - 1);
}

#[test]
fn a_saltelli_sweep_writes_sensitivity_csv_and_its_figure() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("s.toml");
    std::fs::write(
        &path,
        r#"
metrics = ["energy.initial_j", "max_area_m2"]
[set]
duration = 0.05
"net.nodes_per_edge" = 3
[[parameter]]
key = "pilots.speed.*"
min = 10.0
max = 30.0
[[parameter]]
key = "belts.force"
min = 1.0
max = 20.0
[sample]
method = "saltelli"
count = 16
seed = 4
"#,
    )
    .unwrap();
    let plan = LoadedPlan::read(&path).unwrap();
    let out = dir.path().join("out");
    let o = run_sweep(&plan, &out, &Options { quiet: true, ..Options::default() }).unwrap();
    assert_eq!(o.total_runs, 16 * 4);
    let text = std::fs::read_to_string(out.join("sensitivity.csv")).unwrap();
    let mut r = csv::Reader::from_reader(text.as_bytes());
    let rows: Vec<csv::StringRecord> = r.records().map(|x| x.unwrap()).collect();
    assert_eq!(rows.len(), 2 * 2, "two metrics x two parameters");
    // The launch energy 2 v^2 depends on the speed alone: S and ST of the speed
    // are near 1, of the belt force exactly 0 (AB differs from A in it only).
    let get = |m: &str, p: &str, c: usize| -> f64 {
        rows.iter().find(|x| &x[0] == m && &x[1] == p).unwrap()[c].parse().unwrap()
    };
    assert!(get("energy.initial_j", "pilots.speed.*", 2) > 0.9);
    assert!(get("energy.initial_j", "pilots.speed.*", 5) > 0.9);
    assert_eq!(get("energy.initial_j", "belts.force", 2), 0.0);
    assert_eq!(get("energy.initial_j", "belts.force", 5), 0.0);
    assert!(out.join("figures/sensitivity_energy_initial_j.png").exists());
}
