//! The Seed paper's headline results beside this model's, for both default vehicles:
//! `robosalmon seed-check` and the "Against the Seed" section of comparison reports.
//!
//! The Seed (§4) gives two pairs of numbers, the steady turning radius (1.08 m tendon drive,
//! 1.33 m propeller) and the 20/20 zig-zag first overshoot (≈ 11 % and ≈ 40 %, read as
//! 100 × overshoot angle / 20°, docs/model.md §8.2), and orderings between its vehicles. Each
//! number is *reached* when the model is within its tolerance; when it is not, the verdict
//! gives the best the joint calibration could reach for it inside the stated ranges
//! ([`REACHABLE`]), so a miss is stated with numbers rather than hidden.

use crate::config::{VehicleConfig, VehicleKind};
use crate::error::LoadError;
use crate::maneuver::{Maneuver, Metrics};

/// How close the model must come to a Seed number to reach it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Tolerance {
    /// Within this fraction of the Seed's value.
    Relative(f64),
    /// Within this many units of the metric.
    Absolute(f64),
}

impl Tolerance {
    /// Whether `model` reaches `seed`.
    #[must_use]
    pub fn admits(self, seed: f64, model: f64) -> bool {
        model.is_finite()
            && match self {
                Tolerance::Relative(f) => (model - seed).abs() <= f * seed.abs(),
                Tolerance::Absolute(d) => (model - seed).abs() <= d,
            }
    }

    /// "within 5 %" / "within 2.5 points".
    #[must_use]
    pub fn describe(self, unit: &str) -> String {
        match self {
            Tolerance::Relative(f) => format!("within {} %", 100.0 * f),
            Tolerance::Absolute(d) => format!("within {d} {unit}"),
        }
    }
}

/// A number the Seed reports for one of its vehicles.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SeedValue {
    /// The vehicle it belongs to.
    pub kind: VehicleKind,
    /// Metric key `maneuver.metric`.
    pub metric: &'static str,
    /// Description with unit.
    pub quantity: &'static str,
    /// Unit of the metric, for verdicts.
    pub unit: &'static str,
    /// The Seed's value.
    pub value: f64,
    /// How close counts as reached.
    pub tolerance: Tolerance,
    /// Where the Seed gives it.
    pub source: &'static str,
}

/// Every number the Seed reports (§4; overshoots read as 100 × angle / 20°, docs/model.md
/// §8.2). The radii are read off its text to 2–3 digits (5 %); the overshoots are "≈" values
/// (2.5 points, a quarter of the smaller one).
pub const SEED_VALUES: [SeedValue; 4] = [
    SeedValue {
        kind: VehicleKind::Tendon,
        metric: "turn.steady_turn_radius_m",
        quantity: "steady turning radius (m)",
        unit: "m",
        value: 1.08,
        tolerance: Tolerance::Relative(0.05),
        source: "§4, turning circle (Fig. 9)",
    },
    SeedValue {
        kind: VehicleKind::Tendon,
        metric: "zigzag.first_overshoot_pct",
        quantity: "20/20 zig-zag first overshoot (%)",
        unit: "points",
        value: 11.0,
        tolerance: Tolerance::Absolute(2.5),
        source: "§4, zig-zag (Fig. 10): ≈ 11 %",
    },
    SeedValue {
        kind: VehicleKind::Propeller,
        metric: "turn.steady_turn_radius_m",
        quantity: "steady turning radius (m)",
        unit: "m",
        value: 1.33,
        tolerance: Tolerance::Relative(0.05),
        source: "§4, turning circle (Fig. 9)",
    },
    SeedValue {
        kind: VehicleKind::Propeller,
        metric: "zigzag.first_overshoot_pct",
        quantity: "20/20 zig-zag first overshoot (%)",
        unit: "points",
        value: 40.0,
        tolerance: Tolerance::Absolute(2.5),
        source: "§4, zig-zag (Fig. 10): ≈ 40 %",
    },
];

/// The closest a search inside the stated ranges came to a Seed number on its own.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reachable {
    /// The vehicle the Seed number belongs to (tendon or propeller).
    pub kind: VehicleKind,
    /// Metric key `maneuver.metric`.
    pub metric: &'static str,
    /// The closest value any evaluated design reached.
    pub value: f64,
}

/// How the [`REACHABLE`] values were found: the joint calibration, whose every design lies
/// inside the ranges; for each Seed number, the evaluation that came closest to it alone.
pub const REACHABLE_SOURCE: &str = "studies/calibrate_to_seed.toml (differential evolution, 8000 evaluations inside the stated ranges, seed 1), run on the model before its lifting surfaces took their inflow angle (docs/model.md §5.4) and not yet repeated on the model as it is: the closest any evaluated design came";

/// The closest the joint calibration came to each Seed number (its `closest_to_target`).
pub const REACHABLE: [Reachable; 4] = [
    Reachable {
        kind: VehicleKind::Tendon,
        metric: "turn.steady_turn_radius_m",
        value: 1.080,
    },
    Reachable {
        kind: VehicleKind::Tendon,
        metric: "zigzag.first_overshoot_pct",
        value: 10.93,
    },
    Reachable {
        kind: VehicleKind::Propeller,
        metric: "turn.steady_turn_radius_m",
        value: 1.330,
    },
    Reachable {
        kind: VehicleKind::Propeller,
        metric: "zigzag.first_overshoot_pct",
        value: 40.00,
    },
];

/// The Seed's value of `maneuver.metric` for one vehicle, from [`SEED_VALUES`].
#[must_use]
pub fn seed_value(kind: VehicleKind, metric: &str) -> Option<&'static SeedValue> {
    SEED_VALUES
        .iter()
        .find(|v| v.kind == kind && v.metric == metric)
}

/// Whether the model reaches a Seed number, in words: "reached: 1.1 against the Seed's 1.08
/// (within 5 %)", or "not reached: Seed 11, model 1.5 (within 2.5 points needed); the best
/// reachable inside the ranges is 8.29" (or, when a design inside the ranges did reach it,
/// "reachable inside the ranges (the calibration's closest: …)").
///
/// A metric averaged over execute phases (the tendon vehicle's turn and zig-zag) counts as
/// reached only when its whole range over the phases, `phases` = (lowest, highest), lies
/// within the tolerance: the Seed's one run fell at one phase, so a mean inside the tolerance
/// with phases outside it reaches nothing for certain. When the Seed's value lies inside the
/// phase range but the range is wider than the tolerance the verdict is "within the phase
/// spread", with the numbers; it does not count as reached.
#[must_use]
pub fn number_verdict(sv: &SeedValue, model: f64, phases: Option<(f64, f64)>) -> (bool, String) {
    let tol = sv.tolerance.describe(sv.unit);
    let spread = phases.filter(|(lo, hi)| lo.is_finite() && hi.is_finite() && hi > lo);
    let whole = spread.is_none_or(|(lo, hi)| {
        sv.tolerance.admits(sv.value, lo) && sv.tolerance.admits(sv.value, hi)
    });
    if sv.tolerance.admits(sv.value, model) && whole {
        let over = spread.map_or(String::new(), |(lo, hi)| {
            format!(
                ", and so is every execute phase, {} … {}",
                fmt3(lo),
                fmt3(hi)
            )
        });
        return (
            true,
            format!(
                "reached: {} against the Seed's {} ({tol}){over}",
                fmt3(model),
                fmt3(sv.value)
            ),
        );
    }
    if let Some((lo, hi)) = spread {
        if (lo..=hi).contains(&sv.value) || sv.tolerance.admits(sv.value, model) {
            return (
                false,
                format!(
                    "within the phase spread, not reached: Seed {}, model {} (mean) and {} … {} over the execute phases; the whole range must lie {tol}",
                    fmt3(sv.value),
                    fmt3(model),
                    fmt3(lo),
                    fmt3(hi)
                ),
            );
        }
    }
    let best = REACHABLE
        .iter()
        .find(|r| r.kind == sv.kind && r.metric == sv.metric);
    let tail = match best {
        Some(r) if sv.tolerance.admits(sv.value, r.value) => format!(
            "; reachable inside the ranges on the model last calibrated (its closest: {})",
            fmt3(r.value)
        ),
        Some(r) => format!(
            "; the best reachable inside the ranges on the model last calibrated is {}",
            fmt3(r.value)
        ),
        None => String::new(),
    };
    (
        false,
        format!(
            "not reached: Seed {}, model {} ({tol} needed){tail}",
            fmt3(sv.value),
            fmt3(model)
        ),
    )
}

/// The execute-phase range of row `r` for vehicle `kind` (the tendon vehicle's phase-averaged
/// metrics; `None` for the others).
#[must_use]
pub fn phase_range(r: &SeedRow, kind: VehicleKind) -> Option<(f64, f64)> {
    match kind {
        VehicleKind::Tendon => r.phase_range_tendon,
        _ => None,
    }
}

fn fmt3(x: f64) -> String {
    if x.is_finite() {
        let s = format!("{x:.3}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        s.to_string()
    } else {
        "–".into()
    }
}

/// A finding of the Seed: an ordering of one metric between its two vehicles.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SeedClaim {
    /// The finding in words.
    pub claim: &'static str,
    /// Short form for tables.
    pub short: &'static str,
    /// Metric key `maneuver.metric`.
    pub metric: &'static str,
    /// The tendon-drive vehicle's value is the smaller one.
    pub tendon_smaller: bool,
}

/// The Seed's findings (§4 and its conclusions).
pub const SEED_CLAIMS: [SeedClaim; 5] = [
    SeedClaim {
        claim: "the propeller vehicle is faster (maximum surge speed)",
        short: "propeller faster",
        metric: "surge.max_surge_speed_m_s",
        tendon_smaller: true,
    },
    SeedClaim {
        claim: "the propeller vehicle is faster (steady surge speed)",
        short: "propeller faster",
        metric: "surge.steady_surge_speed_m_s",
        tendon_smaller: true,
    },
    SeedClaim {
        claim: "the tendon-drive vehicle turns tighter (steady radius)",
        short: "tendon tighter",
        metric: "turn.steady_turn_radius_m",
        tendon_smaller: true,
    },
    SeedClaim {
        claim: "the tendon-drive vehicle overshoots less in the 20/20 zig-zag",
        short: "tendon less",
        metric: "zigzag.first_overshoot_pct",
        tendon_smaller: true,
    },
    SeedClaim {
        claim: "the tendon-drive vehicle completes the change of heading faster (time to the first 20°)",
        short: "tendon faster",
        metric: "zigzag.initial_turning_time_s",
        tendon_smaller: true,
    },
];

/// Whether a finding holds for the tendon value `a` against the propeller value `b`
/// (`None` when either is missing).
#[must_use]
pub fn claim_holds(c: &SeedClaim, a: f64, b: f64) -> Option<bool> {
    (a.is_finite() && b.is_finite()).then_some((a < b) == c.tendon_smaller)
}

/// One compared quantity of `seed-check`.
#[derive(Debug, Clone, PartialEq)]
pub struct SeedRow {
    /// Description with unit.
    pub quantity: &'static str,
    /// Metric key `maneuver.metric`.
    pub metric: &'static str,
    /// Seed value, tendon vehicle (`None`: not given in numbers).
    pub seed_tendon: Option<f64>,
    /// This model, tendon vehicle.
    pub ours_tendon: f64,
    /// Range over the execute phases, tendon vehicle (phase-averaged metrics).
    pub phase_range_tendon: Option<(f64, f64)>,
    /// Seed value, propeller vehicle.
    pub seed_propeller: Option<f64>,
    /// This model, propeller vehicle.
    pub ours_propeller: f64,
    /// The Seed's ordering, and whether ours has it.
    pub ordering: Option<(&'static str, bool)>,
}

fn get(m: &Metrics, key: &str) -> f64 {
    m.list()
        .into_iter()
        .find(|(k, _)| *k == key)
        .map_or(f64::NAN, |(_, v)| v)
}

/// Runs all four manoeuvres of both default vehicles and builds the comparison: the Seed's
/// numbers from [`SEED_VALUES`], its orderings from [`SEED_CLAIMS`].
///
/// # Errors
/// If a default vehicle does not load; a failed manoeuvre shows as NaN.
pub fn compare() -> Result<Vec<SeedRow>, LoadError> {
    let t = VehicleConfig::load("tendon", &[])?;
    let p = VehicleConfig::load("propeller", &[])?;
    let runs = |c: &VehicleConfig| -> Vec<Option<Metrics>> {
        Maneuver::ALL
            .iter()
            .map(|&m| c.run(m).map(|r| r.0).ok())
            .collect()
    };
    let (rt, rp) = (runs(&t), runs(&p));
    let metric = |r: &[Option<Metrics>], m: Maneuver, k: &str| {
        r[Maneuver::ALL.iter().position(|x| *x == m).unwrap_or(0)]
            .as_ref()
            .map_or(f64::NAN, |x| get(x, k))
    };
    let row = |quantity, m: Maneuver, key: &'static str, full: &'static str| {
        let (a, b) = (metric(&rt, m, key), metric(&rp, m, key));
        let (lo, hi) = (
            metric(&rt, m, &format!("{key}_min")),
            metric(&rt, m, &format!("{key}_max")),
        );
        SeedRow {
            quantity,
            metric: full,
            seed_tendon: seed_value(VehicleKind::Tendon, full).map(|s| s.value),
            ours_tendon: a,
            phase_range_tendon: (lo.is_finite() && hi.is_finite()).then_some((lo, hi)),
            seed_propeller: seed_value(VehicleKind::Propeller, full).map(|s| s.value),
            ours_propeller: b,
            ordering: SEED_CLAIMS
                .iter()
                .find(|c| c.metric == full)
                .and_then(|c| claim_holds(c, a, b).map(|h| (c.short, h))),
        }
    };
    Ok(vec![
        row(
            "maximum surge speed (m/s)",
            Maneuver::Surge,
            "max_surge_speed_m_s",
            "surge.max_surge_speed_m_s",
        ),
        row(
            "steady surge speed (m/s)",
            Maneuver::Surge,
            "steady_surge_speed_m_s",
            "surge.steady_surge_speed_m_s",
        ),
        row(
            "steady turning radius (m)",
            Maneuver::Turn,
            "steady_turn_radius_m",
            "turn.steady_turn_radius_m",
        ),
        row(
            "tactical diameter (m)",
            Maneuver::Turn,
            "tactical_diameter_m",
            "turn.tactical_diameter_m",
        ),
        row(
            "20/20 zig-zag first overshoot (%)",
            Maneuver::Zigzag,
            "first_overshoot_pct",
            "zigzag.first_overshoot_pct",
        ),
        row(
            "20/20 zig-zag first overshoot (deg)",
            Maneuver::Zigzag,
            "first_overshoot_deg",
            "zigzag.first_overshoot_deg",
        ),
        row(
            "20/20 zig-zag: time to the first 20° (s)",
            Maneuver::Zigzag,
            "initial_turning_time_s",
            "zigzag.initial_turning_time_s",
        ),
        row(
            "servo ±30° step: rise time (s)",
            Maneuver::Step,
            "rise_time_s",
            "step.rise_time_s",
        ),
        row(
            "servo ±30° step: settling time (s)",
            Maneuver::Step,
            "settling_time_s",
            "step.settling_time_s",
        ),
        row(
            "forward run: mean electrical power (W)",
            Maneuver::Surge,
            "mean_power_w",
            "surge.mean_power_w",
        ),
        row(
            "forward run: cost of transport (–)",
            Maneuver::Surge,
            "cost_of_transport",
            "surge.cost_of_transport",
        ),
    ])
}

/// The comparison as Markdown: the table (the tendon vehicle's phase-averaged metrics with
/// their range over the execute phases), then a verdict for each of the Seed's numbers.
#[must_use]
pub fn markdown(rows: &[SeedRow]) -> String {
    use crate::display::value;
    let f = |v: Option<f64>| v.map_or_else(|| crate::display::NOT_APPLICABLE.to_string(), value);
    let mut s = String::from("| quantity | Seed, tendon | model, tendon (execute-phase range) | Seed, propeller | model, propeller | Seed's ordering holds |\n|---|---|---|---|---|---|\n");
    for r in rows {
        let ord = r.ordering.map_or_else(
            || "–".to_string(),
            |(what, ok)| format!("{what}: {}", if ok { "yes" } else { "NO" }),
        );
        let tendon = match r.phase_range_tendon {
            Some((lo, hi)) => format!("{} ({} … {})", value(r.ours_tendon), value(lo), value(hi)),
            None => value(r.ours_tendon),
        };
        s.push_str(&format!(
            "| {} | {} | {tendon} | {} | {} | {} |\n",
            r.quantity,
            f(r.seed_tendon),
            f(r.seed_propeller),
            value(r.ours_propeller),
            ord
        ));
    }
    s.push_str("\nThe Seed's numbers:\n");
    for sv in &SEED_VALUES {
        let Some(r) = rows.iter().find(|r| r.metric == sv.metric) else {
            continue;
        };
        let (model, who) = match sv.kind {
            VehicleKind::Tendon => (r.ours_tendon, "tendon drive"),
            VehicleKind::Propeller => (r.ours_propeller, "propeller"),
            // The Seed states no number of a torpedo AUV.
            VehicleKind::Auv => continue,
        };
        s.push_str(&format!(
            "- {who}, {}: {}\n",
            sv.quantity,
            number_verdict(sv, model, phase_range(r, sv.kind)).1
        ));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn verdicts_say_reached_or_give_the_best_reachable_value() {
        let radius = &SEED_VALUES[0];
        let (ok, text) = number_verdict(radius, 1.10, None);
        assert!(ok, "{text}");
        assert!(text.starts_with("reached: 1.1 against the Seed's 1.08 (within 5 %)"));
        let (ok, text) = number_verdict(radius, 1.3, None);
        assert!(!ok);
        assert!(text.contains("not reached: Seed 1.08, model 1.3"), "{text}");
        let overshoot = &SEED_VALUES[1];
        let (ok, text) = number_verdict(overshoot, 1.5, None);
        assert!(!ok);
        assert!(text.contains("within 2.5 points needed"), "{text}");
        assert!(text.contains("reachable inside the ranges"), "{text}");
        assert!(!number_verdict(overshoot, f64::NAN, None).0);
    }

    #[test]
    fn a_phase_averaged_number_is_reached_only_when_every_phase_is() {
        // The Seed's 11 % ± 2.5 points.
        let overshoot = &SEED_VALUES[1];
        assert!((overshoot.value - 11.0).abs() < 1e-12);
        let (ok, text) = number_verdict(overshoot, 11.5, Some((9.0, 13.4)));
        assert!(ok, "{text}");
        assert!(text.contains("every execute phase, 9 … 13.4"), "{text}");
        // The mean is within 2.5 points, a phase is not.
        let (ok, text) = number_verdict(overshoot, 10.1, Some((-5.8, 17.6)));
        assert!(!ok, "{text}");
        assert!(
            text.starts_with("within the phase spread, not reached"),
            "{text}"
        );
        assert!(text.contains("-5.8 … 17.6"), "{text}");
        // The mean is off, the Seed's value inside the spread.
        let (ok, text) = number_verdict(overshoot, -0.488, Some((-14.07, 15.86)));
        assert!(!ok && text.starts_with("within the phase spread"), "{text}");
        // Off, and the spread does not reach it either.
        let (ok, text) = number_verdict(overshoot, 1.0, Some((-2.0, 4.0)));
        assert!(!ok && text.starts_with("not reached"), "{text}");
        // No spread (a single-run metric): the mean alone decides.
        assert!(number_verdict(overshoot, 12.0, Some((12.0, 12.0))).0);
    }

    #[test]
    fn tolerances_admit_their_bounds_and_nothing_past_them() {
        // Relative: 5 % of 1.08 m is 0.054 m, either side; a hair past it is a miss.
        let r = Tolerance::Relative(0.05);
        assert!(r.admits(1.08, 1.08 * 1.05 - 1e-12) && r.admits(1.08, 1.08 * 0.95 + 1e-12));
        assert!(!r.admits(1.08, 1.08 * 1.05 + 1e-9) && !r.admits(1.08, 1.08 * 0.95 - 1e-9));
        // Absolute: 2.5 points around 11 %, whatever the Seed's value.
        let a = Tolerance::Absolute(2.5);
        assert!(a.admits(11.0, 13.5) && a.admits(11.0, 8.5));
        assert!(!a.admits(11.0, 13.500_001) && !a.admits(11.0, 8.499_999));
        // A model that gave nothing reaches nothing.
        for t in [r, a] {
            assert!(!t.admits(1.0, f64::NAN) && !t.admits(1.0, f64::INFINITY));
        }
        assert_eq!(r.describe("m"), "within 5 %");
        assert_eq!(a.describe("points"), "within 2.5 points");
    }
}
