//! The launch scatter of an ensemble: `[dispersion]`, its keys and ranges, and
//! `Scenario::draw` (deterministic from the seed and the flight number alone).

use netcast_core::scenario::{DispersionConfig, PILOT_COUNT};
use netcast_core::Scenario;

#[test]
fn a_draw_depends_on_seed_and_flight_alone() {
    let s = Scenario::default();
    // Flight 7 is the same drawn alone, after other flights, or in reverse order.
    let alone = s.draw(3, 7);
    let in_order: Vec<Scenario> = (0..10).map(|k| s.draw(3, k)).collect();
    let reversed: Vec<Scenario> = (0..10).rev().map(|k| s.draw(3, k)).collect();
    assert_eq!(alone, in_order[7]);
    assert_eq!(alone, reversed[2]);
    // Other flights and other seeds draw other launches.
    assert_ne!(in_order[6].pilots, in_order[7].pilots);
    assert_ne!(s.draw(4, 7).pilots, alone.pilots);
    // Only the launch moves: the rest of the scenario is the nominal one.
    let mut back = alone.clone();
    back.pilots = s.pilots.clone();
    assert_eq!(back, s);
    // The drawn launch is valid at the default scatter.
    alone.validate().unwrap();
}

#[test]
fn no_scatter_gives_the_nominal_flight() {
    let s = Scenario { dispersion: DispersionConfig::NONE, ..Scenario::default() };
    for k in 0..5 {
        assert_eq!(s.draw(11, k), s);
    }
}

#[test]
fn zeroing_one_term_leaves_the_other_draws() {
    let s = Scenario::default();
    let mut t = s.clone();
    t.dispersion.speed_sd = 0.0;
    let (a, b) = (s.draw(5, 2), t.draw(5, 2));
    assert_eq!(b.pilots.speed, s.pilots.speed);
    assert_ne!(a.pilots.speed, s.pilots.speed);
    assert_eq!(
        (a.pilots.angle, a.pilots.azimuth, a.pilots.mass, a.pilots.delay),
        (b.pilots.angle, b.pilots.azimuth, b.pilots.mass, b.pilots.delay)
    );
}

/// A drawn quantity: its name, nominal value, sd, and how to read it from a draw.
type Check = (&'static str, f64, f64, Box<dyn Fn(&Scenario) -> f64>);

#[test]
fn draws_follow_their_distributions_independently_per_pilot() {
    let s = Scenario {
        dispersion: DispersionConfig { speed_sd: 0.5, angle_sd: 2.0, azimuth_sd: 3.0, mass_sd: 0.05, delay_max: 0.004 },
        ..Scenario::default()
    };
    let n = 4000;
    let draws: Vec<Scenario> = (0..n).map(|k| s.draw(1, k)).collect();
    let moments = |f: &dyn Fn(&Scenario) -> f64| {
        let v: Vec<f64> = draws.iter().map(f).collect();
        let m = v.iter().sum::<f64>() / n as f64;
        let sd = (v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (n - 1) as f64).sqrt();
        (m, sd)
    };
    for i in 0..PILOT_COUNT {
        // Means within 4 standard errors of nominal, sds within 5 % (4 of their standard errors, 1.1 %).
        let checks: [Check; 4] = [
            ("speed", 20.0, 0.5, Box::new(move |d: &Scenario| d.pilots.speed[i])),
            ("angle", 45.0, 2.0, Box::new(move |d: &Scenario| d.pilots.angle[i])),
            ("azimuth", 0.0, 3.0, Box::new(move |d: &Scenario| d.pilots.azimuth[i])),
            ("mass", 1.0, 0.05, Box::new(move |d: &Scenario| d.pilots.mass[i])),
        ];
        for (name, nominal, sd, f) in &checks {
            let (m, s) = moments(f.as_ref());
            assert!((m - nominal).abs() < 4.0 * sd / (n as f64).sqrt(), "{name}.{i}: mean {m}");
            assert!((s / sd - 1.0).abs() < 0.05, "{name}.{i}: sd {s}");
        }
        // Delays: uniform on [0, 4 ms): inside it, mean 2 ms, sd 4 ms / sqrt(12).
        let delays: Vec<f64> = draws.iter().map(|d| d.pilots.delay[i]).collect();
        assert!(delays.iter().all(|&d| (0.0..0.004).contains(&d)));
        let (m, sd) = moments(&|d: &Scenario| d.pilots.delay[i]);
        assert!((m - 0.002).abs() < 4.0 * 0.004 / 12f64.sqrt() / (n as f64).sqrt(), "delay.{i}: mean {m}");
        assert!((sd / (0.004 / 12f64.sqrt()) - 1.0).abs() < 0.05, "delay.{i}: sd {sd}");
    }
    // Independent per pilot and per quantity: the correlation of pilot 0's speed with
    // pilot 1's speed and with its own angle is that of independent draws (|r| below
    // 4 / sqrt(n) = 0.063).
    let corr = |f: &dyn Fn(&Scenario) -> f64, g: &dyn Fn(&Scenario) -> f64| {
        let (mf, sf) = moments(f);
        let (mg, sg) = moments(g);
        draws.iter().map(|d| (f(d) - mf) * (g(d) - mg)).sum::<f64>() / ((n - 1) as f64 * sf * sg)
    };
    let speed0 = |d: &Scenario| d.pilots.speed[0];
    for (what, r) in [
        ("speed 0 / speed 1", corr(&speed0, &|d: &Scenario| d.pilots.speed[1])),
        ("speed 0 / angle 0", corr(&speed0, &|d: &Scenario| d.pilots.angle[0])),
        ("speed 0 / delay 3", corr(&speed0, &|d: &Scenario| d.pilots.delay[3])),
    ] {
        assert!(r.abs() < 4.0 / (n as f64).sqrt(), "{what}: r = {r}");
    }
}

#[test]
fn keys_set_and_ranges_are_checked() {
    let mut s = Scenario::default();
    for (key, value) in [
        ("dispersion.speed_sd", 0.3),
        ("dispersion.angle_sd", 1.5),
        ("dispersion.azimuth_sd", 2.5),
        ("dispersion.mass_sd", 0.02),
        ("dispersion.delay_max", 0.002),
    ] {
        s.set(key, &value.to_string()).unwrap();
    }
    s.set("dispersion.speed_sd", "1").unwrap(); // an integer for a float
    assert_eq!(
        s.dispersion,
        DispersionConfig { speed_sd: 1.0, angle_sd: 1.5, azimuth_sd: 2.5, mass_sd: 0.02, delay_max: 0.002 }
    );
    s.validate().unwrap();
    assert!(s.set("dispersion.speed", "1").unwrap_err().to_string().contains("speed_sd"));
    for (key, bad) in [
        ("dispersion.speed_sd", "-0.1"),
        ("dispersion.speed_sd", "nan"),
        ("dispersion.angle_sd", "91"),
        ("dispersion.azimuth_sd", "-1"),
        ("dispersion.mass_sd", "inf"),
        ("dispersion.delay_max", "-0.001"),
    ] {
        let mut t = Scenario::default();
        t.set(key, bad).unwrap();
        let e = t.validate().unwrap_err();
        assert_eq!(e.key(), key, "{bad}");
        assert!(e.to_string().contains("allowed"), "{e}");
    }
    // The table is part of the scenario file format.
    let text = toml::to_string(&s).unwrap();
    assert!(text.contains("[dispersion]"));
    assert_eq!(toml::from_str::<Scenario>(&text).unwrap(), s);
}

#[test]
fn a_draw_out_of_range_is_refused_not_clamped() {
    let mut s = Scenario::default();
    s.dispersion.mass_sd = 5.0; // most draws of a 1 kg mass then fall below 0
    let refused = (0..20).map(|k| s.draw(0, k)).find(|d| d.validate().is_err()).expect("a negative mass is drawn");
    let e = refused.validate().unwrap_err();
    assert!(e.key().starts_with("pilots.mass."), "{e}");
}

#[test]
fn launch_inputs_name_every_drawn_value() {
    let d = Scenario::default().draw(9, 1);
    let inputs = d.launch_inputs();
    assert_eq!(inputs.len(), 5 * PILOT_COUNT);
    assert_eq!(inputs[0], ("pilots.speed.0".to_string(), d.pilots.speed[0]));
    assert_eq!(inputs[7], ("pilots.angle.3".to_string(), d.pilots.angle[3]));
    assert_eq!(inputs[19], ("pilots.delay.3".to_string(), d.pilots.delay[3]));
    // Setting them back on the nominal scenario gives the draw again.
    let mut s = Scenario::default();
    for (k, v) in &inputs {
        s.set(k, &format!("{v:?}")).unwrap();
    }
    assert_eq!(s, d);
}
