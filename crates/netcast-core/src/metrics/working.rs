//! Effective working and first opening (reference scenario, "What a run reports").
//!
//! Fed the spread area A (m^2) and the centre-of-mass axial position z (m) once a
//! step, the tracker finds:
//! - the spells with `A >= f_eff A_d` (default 80%): each from its up-crossing to its
//!   down-crossing, both interpolated linearly between steps. The first spell gives
//!   the effective working time and distance (how far the centre of mass moves along
//!   the axis); later spells (a net that closed and reopened inverted, since the
//!   model has no self-contact) are totalled separately;
//! - the first opening: the largest A between the first up-crossing of
//!   `f_open A_d` (default 50%) and the next down-crossing, refined by a parabola
//!   through the three samples around the discrete maximum, and its time;
//! - the largest A of the whole flight and its time, each discrete maximum refined
//!   by the same parabola (so that it is never below the first opening's peak).

use serde::{Deserialize, Serialize};

/// One spell of effective working.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Spell {
    /// Up-crossing time, s.
    pub start_s: f64,
    /// Down-crossing time (or the end of the run if still open), s.
    pub end_s: f64,
    /// Axial centre-of-mass travel during the spell, m.
    pub distance_m: f64,
    /// Whether the run ended inside this spell.
    pub open_at_end: bool,
}

/// Tracks spells and openings from a stream of (t, A, z) samples.
#[derive(Clone, Debug)]
pub struct WorkingTracker {
    effective_area: f64,
    opening_area: f64,
    prev: Option<(f64, f64, f64)>,
    prev2: Option<(f64, f64)>,
    spell_start: Option<(f64, f64)>,
    /// Completed and open spells.
    pub spells: Vec<Spell>,
    opening: OpeningPhase,
    /// First opening's peak (time s, area m^2), if the net opened.
    pub first_peak: Option<(f64, f64)>,
    /// Largest area of the flight (time s, area m^2).
    pub max_area: (f64, f64),
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum OpeningPhase {
    Before,
    Open,
    Done,
}

/// Linear interpolation of the crossing of `level` between (t0, a0) and (t1, a1),
/// returning the time and the interpolation weight of the second sample.
fn crossing(t0: f64, a0: f64, t1: f64, a1: f64, level: f64) -> (f64, f64) {
    let w = if a1 != a0 { (level - a0) / (a1 - a0) } else { 0.0 };
    (t0 + w * (t1 - t0), w)
}

/// Vertex of the parabola through three equally spaced samples (t1 - h, a0),
/// (t1, a1), (t1 + h, a2): (time, value).
pub fn parabolic_peak(t1: f64, h: f64, a0: f64, a1: f64, a2: f64) -> (f64, f64) {
    let curv = a0 - 2.0 * a1 + a2;
    if curv >= 0.0 {
        return (t1, a1);
    }
    let off = 0.5 * (a0 - a2) / curv;
    let off = off.clamp(-0.5, 0.5);
    (t1 + off * h, a1 - 0.25 * (a0 - a2) * off)
}

impl WorkingTracker {
    /// A tracker for the given area thresholds, m^2.
    pub fn new(effective_area: f64, opening_area: f64) -> Self {
        WorkingTracker {
            effective_area,
            opening_area,
            prev: None,
            prev2: None,
            spell_start: None,
            spells: Vec::new(),
            opening: OpeningPhase::Before,
            first_peak: None,
            max_area: (0.0, 0.0),
        }
    }

    /// Feeds one sample: time t (s), spread area a (m^2), axial centre of mass z (m).
    pub fn push(&mut self, t: f64, a: f64, z: f64) {
        if a > self.max_area.1 {
            self.max_area = (t, a);
        }
        match self.prev {
            None => {
                if a >= self.effective_area {
                    self.spell_start = Some((t, z));
                }
                if a >= self.opening_area {
                    self.opening = OpeningPhase::Open;
                    self.first_peak = Some((t, a));
                }
            }
            Some((t0, a0, z0)) => {
                // A discrete maximum at the previous sample, refined as the first
                // opening's peak is, so that the flight's largest area is never
                // below that peak.
                if let Some((_, am)) = self.prev2 {
                    if a0 >= am && a0 > a {
                        let (tp, ap) = parabolic_peak(t0, t - t0, am, a0, a);
                        if ap > self.max_area.1 {
                            self.max_area = (tp, ap);
                        }
                    }
                }
                let ea = self.effective_area;
                if a0 < ea && a >= ea {
                    let (tc, w) = crossing(t0, a0, t, a, ea);
                    self.spell_start = Some((tc, z0 + w * (z - z0)));
                } else if a0 >= ea && a < ea {
                    let (tc, w) = crossing(t0, a0, t, a, ea);
                    let (ts, zs) = self.spell_start.take().expect("a spell is open above the threshold");
                    self.spells.push(Spell {
                        start_s: ts,
                        end_s: tc,
                        distance_m: z0 + w * (z - z0) - zs,
                        open_at_end: false,
                    });
                }
                let oa = self.opening_area;
                match self.opening {
                    OpeningPhase::Before if a >= oa => {
                        self.opening = OpeningPhase::Open;
                        self.first_peak = Some((t, a));
                    }
                    OpeningPhase::Open => {
                        // A discrete maximum at the previous sample: refine it.
                        if let Some((_, am)) = self.prev2 {
                            if a0 >= am && a0 > a && a0 >= oa {
                                let best = self.first_peak.map_or(0.0, |p| p.1);
                                let (tp, ap) = parabolic_peak(t0, t - t0, am, a0, a);
                                if ap > best {
                                    self.first_peak = Some((tp, ap));
                                }
                            }
                        }
                        if a > self.first_peak.map_or(0.0, |p| p.1) {
                            self.first_peak = Some((t, a));
                        }
                        if a < oa {
                            self.opening = OpeningPhase::Done;
                        }
                    }
                    _ => {}
                }
            }
        }
        self.prev2 = self.prev.map(|(t0, a0, _)| (t0, a0));
        self.prev = Some((t, a, z));
    }

    /// Whether the first spell of effective working has ended: the effective
    /// working time and distance are final.
    pub fn first_spell_over(&self) -> bool {
        !self.spells.is_empty()
    }

    /// All spells, the one still open at the last sample included.
    pub fn all_spells(&self) -> Vec<Spell> {
        let mut s = self.spells.clone();
        if let (Some((ts, zs)), Some((t, _, z))) = (self.spell_start, self.prev) {
            s.push(Spell { start_s: ts, end_s: t, distance_m: z - zs, open_at_end: true });
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The flight's largest area is refined at its discrete maximum as the first
    /// opening's peak is, so it is never below it: on samples of a parabola whose
    /// vertex falls between samples the discrete maximum was kept, below the
    /// refined peak (the capture scenarios' summaries had `peak_area_m2` above
    /// `max_area_m2` by 7e-9 m^2). Both now find the vertex exactly.
    #[test]
    fn the_largest_area_is_refined_and_never_below_the_first_peak() {
        let area = |t: f64| 100.0 - 40.0 * (t - 1.013) * (t - 1.013);
        let mut w = WorkingTracker::new(80.0, 50.0);
        for k in 0..=300 {
            let t = k as f64 * 0.01;
            w.push(t, area(t), t);
        }
        let (tp, ap) = w.first_peak.unwrap();
        let (tm, am) = w.max_area;
        assert!(am >= ap, "max {am} below the peak {ap}");
        assert!((tm - 1.013).abs() < 1e-12 && (am - 100.0).abs() < 1e-12, "max ({tm}, {am})");
        assert!((tp - 1.013).abs() < 1e-12 && (ap - 100.0).abs() < 1e-12, "peak ({tp}, {ap})");
        // A later, higher opening is the flight's largest, refined too.
        let mut w = WorkingTracker::new(80.0, 50.0);
        for k in 0..=600 {
            let t = k as f64 * 0.01;
            let a = if t < 3.0 { area(t) } else { 120.0 - 40.0 * (t - 4.507) * (t - 4.507) };
            w.push(t, a.max(0.0), t);
        }
        let (tm, am) = w.max_area;
        assert!((tm - 4.507).abs() < 1e-12 && (am - 120.0).abs() < 1e-12, "max ({tm}, {am})");
        assert!(w.first_peak.unwrap().1 < 100.0 + 1e-12);
    }
}
