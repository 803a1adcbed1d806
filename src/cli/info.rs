//! `robosalmon keys`, `robosalmon metrics` and `robosalmon init`: what a vehicle's keys and the
//! manoeuvres' metrics are called, with units, provenance, ranges and definitions (an aligned
//! table or tab-separated values), and the built-in files written out for editing.

use robosalmon::config::{format_f64, Stated, VehicleSpec};
use robosalmon::maneuver::Maneuver;
use robosalmon::study::comparison::display_path;

use super::out_of_range;

/// How a listing is printed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// Columns aligned for reading, under a header.
    Table,
    /// Tab-separated values with a header line, for other programs.
    Tsv,
}

/// The rows under `header`, aligned (the last column as it is) or tab-separated.
fn render(header: &[&str], rows: &[Vec<String>], format: Format) -> String {
    let clean = |c: &str| c.replace(['\t', '\n', '\r'], " ");
    let mut out = String::new();
    match format {
        Format::Tsv => {
            out.push_str(&header.join("\t"));
            out.push('\n');
            for r in rows {
                out.push_str(&r.iter().map(|c| clean(c)).collect::<Vec<_>>().join("\t"));
                out.push('\n');
            }
        }
        Format::Table => {
            let mut widths: Vec<usize> = header.iter().map(|h| h.chars().count()).collect();
            for r in rows {
                for (w, c) in widths.iter_mut().zip(r) {
                    *w = (*w).max(c.chars().count());
                }
            }
            let head: Vec<String> = header.iter().map(|h| (*h).to_string()).collect();
            for r in std::iter::once(&head).chain(rows) {
                let last = r.len().saturating_sub(1);
                let mut line = String::new();
                for (i, c) in r.iter().enumerate() {
                    if i == last {
                        line.push_str(&clean(c));
                    } else {
                        let pad = widths[i].saturating_sub(c.chars().count());
                        line.push_str(&clean(c));
                        line.push_str(&" ".repeat(pad + 2));
                    }
                }
                out.push_str(line.trim_end());
                out.push('\n');
            }
        }
    }
    out
}

/// A value as the listing shows it: numbers as they read back, a file path relative to the
/// current folder.
fn shown(v: &toml::Value) -> String {
    match v {
        toml::Value::Float(x) => format_f64(*x),
        toml::Value::String(s) => display_path(std::path::Path::new(s)),
        other => other.to_string(),
    }
}

/// `robosalmon keys VEHICLE`: every key of the vehicle (and its hull) with value, unit, tag,
/// range, where it is written and its source.
pub fn keys(vehicle: &str, sets: &[String], format: Format, strict: bool) -> anyhow::Result<()> {
    let spec = VehicleSpec::load(vehicle)?;
    let design = spec.parse_sets(sets)?;
    out_of_range(strict, &spec.build(&design)?.warnings)?;
    let keys = spec.keys(&design)?;
    let rows: Vec<Vec<String>> = keys
        .iter()
        .map(|k| {
            let from = match &k.stated {
                Stated::File { path, line } if format == Format::Tsv => {
                    format!("{}:{line}", display_path(path))
                }
                Stated::File { path, line } => format!(
                    "{}:{line}",
                    path.file_name()
                        .map_or_else(|| display_path(path), |f| f.to_string_lossy().into())
                ),
                Stated::Design => "--set".into(),
                Stated::Default => "default".into(),
                Stated::Derived { from } => format!("derived from {}", from.join(", ")),
            };
            vec![
                k.key.clone(),
                shown(&k.value),
                k.unit.unwrap_or("").to_string(),
                k.tag.map_or("", |t| t.letter()).to_string(),
                k.range
                    .map(|(lo, hi)| format!("[{lo}, {hi}]"))
                    .unwrap_or_default(),
                from,
                k.source.clone(),
            ]
        })
        .collect();
    let mut s = String::new();
    if format == Format::Table {
        s.push_str(&format!(
            "{} ({} keys): {}{}\n",
            vehicle,
            rows.len(),
            display_path(spec.path()),
            spec.hull_file()
                .map(|h| format!(", hull {}", display_path(h)))
                .unwrap_or_default()
        ));
    }
    s.push_str(&render(
        &["KEY", "VALUE", "UNIT", "TAG", "RANGE", "FROM", "SOURCE"],
        &rows,
        format,
    ));
    print!("{s}");
    Ok(())
}

/// `robosalmon metrics [MANEUVER]`: every metric (`<maneuver>.<name>`) with unit and
/// definition.
pub fn metrics(maneuver: Option<Maneuver>, format: Format) -> anyhow::Result<()> {
    let chosen: Vec<Maneuver> = maneuver.map_or_else(|| Maneuver::ALL.to_vec(), |m| vec![m]);
    let mut rows = Vec::new();
    for m in chosen {
        for (n, d) in m.metric_names().iter().zip(m.metric_descriptions()) {
            let d = d.split_whitespace().collect::<Vec<_>>().join(" ");
            let unit =
                robosalmon::names::unit(n).unwrap_or(if d.contains("(–)") { "–" } else { "" });
            rows.push(vec![format!("{}.{n}", m.name()), unit.to_string(), d]);
        }
    }
    print!(
        "{}",
        render(&["METRIC", "UNIT", "DEFINITION"], &rows, format)
    );
    Ok(())
}

/// `robosalmon init DIR`: the embedded defaults written into `DIR` for editing.
pub fn init(dir: &std::path::Path) -> anyhow::Result<()> {
    let written = robosalmon::defaults::init(dir)?;
    println!(
        "wrote {} files into {} (data/ and studies/); run from there, and `tendon`, `propeller` and the studies use them",
        written.len(),
        dir.display()
    );
    Ok(())
}
