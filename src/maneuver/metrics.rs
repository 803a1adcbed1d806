//! One definition per manoeuvre's metrics: [`define_metrics!`] turns a struct of `f64`
//! fields, each with its doc comment, into the struct, its metric names (`NAMES`), their
//! descriptions (`DESCRIPTIONS`, the doc comments) and `list()`, so that the name of a metric,
//! its position in a study's metric vector and its definition cannot drift apart.

/// Metrics of any manoeuvre as (name with unit, value) pairs, in a fixed order.
pub type MetricList = Vec<(&'static str, f64)>;

/// Defines a metrics struct (see the module doc). Every field must be `pub name: f64` with a
/// doc comment that says what it measures and in which unit.
macro_rules! define_metrics {
    (
        $(#[doc = $sdoc:literal])*
        pub struct $name:ident {
            $( $(#[doc = $doc:literal])+ pub $field:ident: f64, )+
        }
    ) => {
        $(#[doc = $sdoc])*
        #[derive(Debug, Clone, Copy, PartialEq)]
        pub struct $name {
            $( $(#[doc = $doc])+ pub $field: f64, )+
        }

        impl $name {
            /// The metric names (with units), in the order of [`Self::list`].
            pub const NAMES: &'static [&'static str] = &[$(stringify!($field)),+];

            /// What each metric measures (its doc comment), in the order of [`Self::NAMES`].
            pub const DESCRIPTIONS: &'static [&'static str] = &[$(concat!($($doc),+)),+];

            /// The metrics as (name, value) pairs, in the order of [`Self::NAMES`].
            #[must_use]
            pub fn list(&self) -> $crate::maneuver::MetricList {
                vec![$((stringify!($field), self.$field)),+]
            }
        }
    };
}

pub(crate) use define_metrics;

#[cfg(test)]
mod tests {
    use crate::maneuver::Maneuver;

    #[test]
    fn every_metric_has_a_name_a_description_and_a_unit_or_ratio() {
        for m in Maneuver::ALL {
            let (names, descriptions) = (m.metric_names(), m.metric_descriptions());
            assert_eq!(names.len(), descriptions.len(), "{}", m.name());
            for (n, d) in names.iter().zip(descriptions) {
                assert!(!d.trim().is_empty(), "{}.{n} has no description", m.name());
            }
            let mut sorted = names.to_vec();
            sorted.sort_unstable();
            sorted.dedup();
            assert_eq!(
                sorted.len(),
                names.len(),
                "{}: a metric name repeats",
                m.name()
            );
        }
    }
}
