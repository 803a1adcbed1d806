//! The Seed paper's headline results beside this model's, for both default vehicles:
//! `robosalmon seed-check`. The Seed (§4) reports the orderings and two pairs of numbers: the
//! steady turning radius (1.08 m tendon, 1.33 m propeller) and the 20/20 zig-zag overshoot
//! (≈ 11 % and ≈ 40 %, read as 100 × overshoot angle / 20°, physics.md §8.2).

use crate::config::{VehicleConfig, VehicleKind};
use crate::error::LoadError;
use crate::maneuver::{Maneuver, Metrics};

/// One compared quantity.
#[derive(Debug, Clone, PartialEq)]
pub struct SeedRow {
    /// Description with unit.
    pub quantity: &'static str,
    /// Seed value, tendon vehicle (`None`: not given in numbers).
    pub seed_tendon: Option<f64>,
    /// This model, tendon vehicle.
    pub ours_tendon: f64,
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

/// The Seed's value of `maneuver.metric` for one vehicle, from [`SEED_VALUES`].
#[must_use]
pub fn seed_value(kind: VehicleKind, metric: &str) -> Option<f64> {
    SEED_VALUES
        .iter()
        .find(|v| v.kind == kind && v.metric == metric)
        .map(|v| v.value)
}

/// Runs all four manoeuvres of both default vehicles and builds the comparison: the Seed's
/// numbers from [`SEED_VALUES`], its orderings from [`SEED_CLAIMS`].
///
/// # Errors
/// If a default vehicle does not load; a failed manoeuvre shows as NaN.
pub fn compare() -> Result<Vec<SeedRow>, LoadError> {
    let t = VehicleConfig::load("tendon", &[])?;
    let p = VehicleConfig::load("propeller", &[])?;
    let run = |c: &VehicleConfig, m: Maneuver| c.run(m).map(|r| r.0).ok();
    let metric =
        |c: &VehicleConfig, m: Maneuver, k: &str| run(c, m).map_or(f64::NAN, |r| get(&r, k));
    let row = |quantity, m: Maneuver, key: &str, short: &'static str| {
        let (a, b) = (metric(&t, m, key), metric(&p, m, key));
        let full = format!("{}.{key}", m.name());
        SeedRow {
            quantity,
            seed_tendon: seed_value(VehicleKind::Tendon, &full),
            ours_tendon: a,
            seed_propeller: seed_value(VehicleKind::Propeller, &full),
            ours_propeller: b,
            ordering: SEED_CLAIMS
                .iter()
                .find(|c| c.metric == full)
                .map(|c| (short, (a < b) == c.tendon_smaller)),
        }
    };
    Ok(vec![
        row(
            "maximum surge speed (m/s)",
            Maneuver::Surge,
            "max_surge_speed_m_s",
            "propeller faster",
        ),
        row(
            "steady surge speed (m/s)",
            Maneuver::Surge,
            "steady_surge_speed_m_s",
            "propeller faster",
        ),
        row(
            "steady turning radius (m)",
            Maneuver::Turn,
            "steady_turn_radius_m",
            "tendon tighter",
        ),
        row(
            "tactical diameter (m)",
            Maneuver::Turn,
            "tactical_diameter_m",
            "",
        ),
        row(
            "20/20 zig-zag first overshoot (%)",
            Maneuver::Zigzag,
            "first_overshoot_pct",
            "tendon less",
        ),
        row(
            "20/20 zig-zag first overshoot (deg; Seed: its % × 20°/100)",
            Maneuver::Zigzag,
            "first_overshoot_deg",
            "",
        ),
        row(
            "servo ±30° step: rise time (s)",
            Maneuver::Step,
            "rise_time_s",
            "",
        ),
        row(
            "servo ±30° step: settling time (s)",
            Maneuver::Step,
            "settling_time_s",
            "",
        ),
        row(
            "forward run: mean electrical power (W)",
            Maneuver::Surge,
            "mean_power_w",
            "",
        ),
        row(
            "forward run: cost of transport (–)",
            Maneuver::Surge,
            "cost_of_transport",
            "",
        ),
    ])
}

/// The comparison as a Markdown table.
#[must_use]
pub fn markdown(rows: &[SeedRow]) -> String {
    let f = |v: Option<f64>| v.map_or_else(|| "–".to_string(), |x| format!("{x:.3}"));
    let mut s = String::from("| quantity | Seed, tendon | model, tendon | Seed, propeller | model, propeller | Seed's ordering holds |\n|---|---|---|---|---|---|\n");
    for r in rows {
        let ord = r.ordering.map_or_else(
            || "–".to_string(),
            |(what, ok)| format!("{what}: {}", if ok { "yes" } else { "NO" }),
        );
        s.push_str(&format!(
            "| {} | {} | {:.3} | {} | {:.3} | {} |\n",
            r.quantity,
            f(r.seed_tendon),
            r.ours_tendon,
            f(r.seed_propeller),
            r.ours_propeller,
            ord
        ));
    }
    s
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
    /// The Seed's value.
    pub value: f64,
    /// Where the Seed gives it.
    pub source: &'static str,
}

/// Every number the Seed reports (§4; overshoots read as 100 × angle / 20°, physics.md §8.2).
pub const SEED_VALUES: [SeedValue; 6] = [
    SeedValue {
        kind: VehicleKind::Tendon,
        metric: "turn.steady_turn_radius_m",
        quantity: "steady turning radius (m)",
        value: 1.08,
        source: "§4, turning circle (Fig. 9)",
    },
    SeedValue {
        kind: VehicleKind::Tendon,
        metric: "zigzag.first_overshoot_pct",
        quantity: "20/20 zig-zag overshoot (%)",
        value: 11.0,
        source: "§4, zig-zag (Fig. 10): ≈ 11 %",
    },
    SeedValue {
        kind: VehicleKind::Tendon,
        metric: "zigzag.first_overshoot_deg",
        quantity: "20/20 zig-zag overshoot (deg; Seed: its % × 20°/100)",
        value: 2.2,
        source: "derived from ≈ 11 %",
    },
    SeedValue {
        kind: VehicleKind::Propeller,
        metric: "turn.steady_turn_radius_m",
        quantity: "steady turning radius (m)",
        value: 1.33,
        source: "§4, turning circle (Fig. 9)",
    },
    SeedValue {
        kind: VehicleKind::Propeller,
        metric: "zigzag.first_overshoot_pct",
        quantity: "20/20 zig-zag overshoot (%)",
        value: 40.0,
        source: "§4, zig-zag (Fig. 10): ≈ 40 %",
    },
    SeedValue {
        kind: VehicleKind::Propeller,
        metric: "zigzag.first_overshoot_deg",
        quantity: "20/20 zig-zag overshoot (deg; Seed: its % × 20°/100)",
        value: 8.0,
        source: "derived from ≈ 40 %",
    },
];

/// A finding of the Seed: an ordering of one metric between its two vehicles.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SeedClaim {
    /// The finding in words.
    pub claim: &'static str,
    /// Metric key `maneuver.metric`.
    pub metric: &'static str,
    /// The tendon-drive vehicle's value is the smaller one.
    pub tendon_smaller: bool,
}

/// The Seed's findings (§4 and its conclusions).
pub const SEED_CLAIMS: [SeedClaim; 5] = [
    SeedClaim {
        claim: "the propeller vehicle is faster (maximum surge speed)",
        metric: "surge.max_surge_speed_m_s",
        tendon_smaller: true,
    },
    SeedClaim {
        claim: "the propeller vehicle is faster (steady surge speed)",
        metric: "surge.steady_surge_speed_m_s",
        tendon_smaller: true,
    },
    SeedClaim {
        claim: "the tendon-drive vehicle turns tighter (steady radius)",
        metric: "turn.steady_turn_radius_m",
        tendon_smaller: true,
    },
    SeedClaim {
        claim: "the tendon-drive vehicle overshoots less in the 20/20 zig-zag",
        metric: "zigzag.first_overshoot_pct",
        tendon_smaller: true,
    },
    SeedClaim {
        claim: "the tendon-drive vehicle completes the change of heading faster (time to the first 20°)",
        metric: "zigzag.initial_turning_time_s",
        tendon_smaller: true,
    },
];
