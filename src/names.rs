//! What a key or metric name says by itself: its unit, written as the name's suffix
//! (`arm_radius_m`, `steady_surge_speed_m_s`), and the known names nearest to a mistyped one.

/// Name suffixes and the units they stand for, longest first so that `_m_s` wins over `_s`.
const SUFFIXES: [(&str, &str); 37] = [
    ("_kg_m2_per_rad2", "kg·m²/rad²"),
    ("_kg_m_per_rad2", "kg·m/rad²"),
    ("_kg_m2_per_rad", "kg·m²/rad"),
    ("_n_m_s_per_rad", "N·m·s/rad"),
    ("_kg_m_per_rad", "kg·m/rad"),
    ("_v_s_per_rad", "V·s/rad"),
    ("_v_per_rad_s", "V/(rad·s)"),
    ("_kg_per_rad", "kg/rad"),
    ("_rad_per_m", "rad/m"),
    ("_n_m_per_a", "N·m/A"),
    ("_v_per_rad", "V/rad"),
    ("_per_rad2", "1/rad²"),
    ("_kg_per_m", "kg/m"),
    ("_per_rad", "1/rad"),
    ("_per_s", "1/s"),
    ("_kg_m3", "kg/m³"),
    ("_kg_m2", "kg·m²"),
    ("_deg_s", "°/s"),
    ("_kg_m", "kg·m"),
    ("_n_m", "N·m"),
    ("_m_s", "m/s"),
    ("_ohm", "Ω"),
    ("_pct", "%"),
    ("_deg", "°"),
    ("_rad", "rad"),
    ("_rpm", "rpm"),
    ("_m2", "m²"),
    ("_hz", "Hz"),
    ("_kg", "kg"),
    ("_s2", "s²"),
    ("_m", "m"),
    ("_s", "s"),
    ("_v", "V"),
    ("_a", "A"),
    ("_w", "W"),
    ("_n", "N"),
    ("_h", "H"),
];

/// Words that end the names of dimensionless values (`gear_ratio`, `drag_coefficient`).
const DIMENSIONLESS: [&str; 9] = [
    "coefficient",
    "index",
    "factor",
    "ratio",
    "efficiency",
    "fraction",
    "deduction",
    "beta",
    "drift",
];

/// The unit a key or metric name states by its suffix (`"m/s"`), `"–"` for a name of a
/// dimensionless kind (a coefficient, factor, ratio, …), `None` when the name says nothing.
#[must_use]
pub fn unit(name: &str) -> Option<&'static str> {
    // A statistic over samples (`q90(turn.steady_turn_radius_m)`) has its metric's unit.
    let name = name
        .strip_suffix(')')
        .and_then(|n| n.split_once('('))
        .map_or(name, |(_, inner)| inner);
    let last = name.rsplit('.').next().unwrap_or(name);
    // The least and largest of a quantity have its unit (`first_overshoot_deg_min`).
    let last = last
        .strip_suffix("_min")
        .or_else(|| last.strip_suffix("_max"))
        .unwrap_or(last);
    SUFFIXES
        .iter()
        .find(|(suffix, _)| last.ends_with(suffix) && last.len() > suffix.len())
        .map(|(_, unit)| *unit)
        .or_else(|| {
            DIMENSIONLESS
                .iter()
                .any(|w| last.ends_with(w))
                .then_some("–")
        })
}

/// Levenshtein distance between two names, in characters.
fn distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut diagonal = row[0];
        row[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let next = (diagonal + usize::from(ca != *cb))
                .min(row[j] + 1)
                .min(row[j + 1] + 1);
            diagonal = row[j + 1];
            row[j + 1] = next;
        }
    }
    row[b.len()]
}

/// The words of a name: its parts between dots and underscores (`turn.steady_turn_radius_m` →
/// turn, steady, turn, radius, m).
fn words(name: &str) -> Vec<&str> {
    name.split(['.', '_']).filter(|w| !w.is_empty()).collect()
}

/// Whether `needle` appears in `hay` in order, other words allowed between.
fn in_order(hay: &[&str], needle: &[&str]) -> bool {
    let mut rest = hay.iter();
    needle.iter().all(|n| rest.any(|h| h == n))
}

/// The known names nearest to `name` (at most three):
///
/// - first, the names that hold every word of `name` in its order, with the fewest words
///   added: a name given without its section (`fin_span_m` → `tail.fin_span_m`) or without a
///   word (`surge.steady_speed` → `surge.steady_surge_speed_m_s`, `turn.turn_radius_m` →
///   `turn.steady_turn_radius_m`);
/// - else the names at the smallest edit distance, if that is small enough to be a typing
///   slip: a third of the name's length, at least 2.
#[must_use]
pub fn closest<'k>(name: &str, known: impl IntoIterator<Item = &'k str>) -> Vec<&'k str> {
    let known: Vec<&'k str> = known.into_iter().collect();
    let want = words(name);
    let mut fewest = usize::MAX;
    let mut fuller: Vec<&str> = Vec::new();
    for &k in known.iter().filter(|&&k| k != name) {
        let have = words(k);
        if want.is_empty() || !in_order(&have, &want) {
            continue;
        }
        let added = have.len() - want.len();
        if added < fewest {
            fewest = added;
            fuller.clear();
        }
        if added == fewest && fuller.len() < 3 && !fuller.contains(&k) {
            fuller.push(k);
        }
    }
    if !fuller.is_empty() {
        return fuller;
    }
    let mut best: Vec<&str> = Vec::new();
    let mut best_d = (name.chars().count() / 3).max(2);
    for k in known {
        let d = distance(name, k);
        if d < best_d {
            best_d = d;
            best.clear();
        }
        if d == best_d && best.len() < 3 && !best.contains(&k) {
            best.push(k);
        }
    }
    best
}

/// `; did you mean `a` or `b`?` for the nearest names, or nothing when none is near.
#[must_use]
pub fn did_you_mean(near: &[&str]) -> String {
    match near {
        [] => String::new(),
        [one] => format!("; did you mean `{one}`?"),
        [init @ .., last] => format!(
            "; did you mean {} or `{last}`?",
            init.iter()
                .map(|n| format!("`{n}`"))
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn units_come_from_the_longest_suffix() {
        assert_eq!(unit("tendon.arm_radius_m"), Some("m"));
        assert_eq!(unit("surge.steady_surge_speed_m_s"), Some("m/s"));
        assert_eq!(unit("servo.motor.torque_constant_n_m_per_a"), Some("N·m/A"));
        assert_eq!(unit("q90(turn.steady_turn_radius_m)"), Some("m"));
        assert_eq!(unit("mean(tendon.surge.mean_power_w)"), Some("W"));
        assert_eq!(unit("environment.water_density_kg_m3"), Some("kg/m³"));
        assert_eq!(unit("servo.gear_ratio"), Some("–"));
        assert_eq!(unit("zigzag.first_overshoot_pct_max"), Some("%"));
        assert_eq!(unit("servo.electrical"), None);
        assert_eq!(unit("tail.joints"), None);
        assert_eq!(unit("hull.n_rr_kg_m2_per_rad2"), Some("kg·m²/rad²"));
        assert_eq!(unit("hull.y_vv_kg_per_m"), Some("kg/m"));
        assert_eq!(unit("hull.n_vdot_kg_m"), Some("kg·m"));
        assert_eq!(unit("autopilot.heading_ki_per_s"), Some("1/s"));
        assert_eq!(unit("autopilot.depth_kp_rad_per_m"), Some("rad/m"));
        assert_eq!(unit("rudder.lift_coefficient_per_rad"), Some("1/rad"));
    }

    #[test]
    fn the_closest_names_are_those_within_a_typing_slip() {
        let known = [
            "surge.mean_power_w",
            "surge.peak_current_a",
            "turn.advance_m",
        ];
        assert_eq!(
            closest("surge.mean_powr_w", known),
            vec!["surge.mean_power_w"]
        );
        assert!(closest("zigzag.anything_at_all", known).is_empty());
        // A name without its section, or without one of its words, finds the fuller name
        // (an edit-distance neighbour that swaps a word does not win over it).
        let metrics = [
            "surge.steady_surge_speed_m_s",
            "surge.max_surge_speed_m_s",
            "surge.steady_drift",
            "turn.steady_turn_radius_m",
            "turn.steady_turn_radius_speed_m",
            "tail.fin_span_m",
            "tail.fin_chord_m",
        ];
        assert_eq!(
            closest("surge.steady_speed", metrics),
            vec!["surge.steady_surge_speed_m_s"]
        );
        assert_eq!(
            closest("turn.turn_radius_m", metrics),
            vec!["turn.steady_turn_radius_m"]
        );
        assert_eq!(closest("fin_span_m", metrics), vec!["tail.fin_span_m"]);
        // A typing slip still finds its name.
        assert_eq!(closest("tail.fin_spam_m", metrics), vec!["tail.fin_span_m"]);
        assert_eq!(distance("kitten", "sitting"), 3);
        assert_eq!(
            did_you_mean(&["a", "b", "c"]),
            "; did you mean `a`, `b` or `c`?"
        );
    }
}
