//! A report as a small document tree, written twice: as one self-contained HTML file (figures
//! inline as SVG, styles inline, no script, nothing fetched) and as Markdown that links the
//! figures' SVG files beside it.
//!
//! Text is plain; a span between backticks becomes code. Numbers are formatted by
//! [`num`] and [`crate::display`], which write "—" for a missing or non-finite value (one
//! that does not apply), never "NaN" or 0.

use std::fmt::Write as _;

use crate::display::NOT_APPLICABLE;

/// One block of a report.
#[derive(Debug, Clone)]
pub enum Block {
    /// A heading of level 2 or 3 (level 1 is the title).
    Heading(u8, String),
    /// A paragraph of plain text; a span between backticks becomes code.
    Para(String),
    /// A bulleted list.
    List(Vec<String>),
    /// A table: header cells, rows, and a caption above it (may be empty).
    Table {
        /// Caption shown above the table; empty for none.
        caption: String,
        /// Header cells, one per column.
        head: Vec<String>,
        /// Body rows (each as long as `head`).
        rows: Vec<Vec<String>>,
    },
    /// A figure: the SVG text, the file it was written to (for Markdown) and its caption.
    Figure {
        /// File stem, also the HTML anchor.
        stem: String,
        /// The SVG document.
        svg: String,
        /// Caption shown under the figure after its number ("Figure n.").
        caption: String,
    },
    /// Pre-formatted text (a vehicle file).
    Code(String),
    /// A collapsed section (HTML `<details>`; Markdown shows it in full).
    Details(String, Vec<Block>),
}

/// A whole report: a title and its blocks, rendered as HTML or as Markdown.
#[derive(Debug, Clone, Default)]
pub struct Doc {
    /// Title of the report: the HTML `<title>` and level-1 heading.
    pub title: String,
    /// Blocks in order.
    pub blocks: Vec<Block>,
}

/// Formats a number with `digits` decimals (scientific notation outside 10⁻³ … 10⁶), "—"
/// when not finite (a value that does not apply, see [`crate::display`]).
#[must_use]
pub fn num(v: f64, digits: usize) -> String {
    if !v.is_finite() {
        return NOT_APPLICABLE.into();
    }
    let a = v.abs();
    if a != 0.0 && !(1e-3..1e6).contains(&a) {
        format!("{v:.digits$e}")
    } else {
        format!("{v:.digits$}")
    }
}

/// Formats a value with `n` significant digits (a standard error, a tolerance), "—" when not
/// finite.
#[must_use]
pub fn sig(v: f64, n: usize) -> String {
    crate::display::significant(v, n)
}

fn esc(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            _ => o.push(c),
        }
    }
    o
}

/// Escapes `s` for HTML and turns `code` spans into `<code>`.
fn inline_html(s: &str) -> String {
    let mut o = String::new();
    for (i, part) in s.split('`').enumerate() {
        if i % 2 == 1 {
            let _ = write!(o, "<code>{}</code>", esc(part));
        } else {
            o.push_str(&esc(part));
        }
    }
    o
}

fn cell_md(s: &str) -> String {
    s.replace('|', "\\|").replace('\n', " ")
}

/// Strips the XML prologue plotters may emit, so the SVG can sit inside HTML.
fn svg_body(svg: &str) -> &str {
    svg.find("<svg").map_or(svg, |i| &svg[i..])
}

const STYLE: &str = "body{font-family:system-ui,-apple-system,'Segoe UI',sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;color:#222;line-height:1.45}\
h1{border-bottom:2px solid #1f77b4;padding-bottom:.2em}h2{margin-top:2em;border-bottom:1px solid #ddd}\
table{border-collapse:collapse;margin:.6em 0 1.4em;font-size:.92em}th,td{border:1px solid #ccc;padding:.25em .6em;text-align:left}\
th{background:#f3f6fa}td.n{text-align:right;font-variant-numeric:tabular-nums}caption{caption-side:top;text-align:left;font-weight:600;padding:.3em 0}\
figure{margin:1.2em 0;padding:.5em;border:1px solid #eee}figure svg{max-width:100%;height:auto;display:block}\
figcaption{font-size:.9em;color:#444;margin-top:.4em}code{background:#f4f4f4;padding:0 .2em}pre{background:#f7f7f7;padding:.8em;overflow-x:auto;font-size:.85em}\
details{margin:.6em 0}summary{cursor:pointer;font-weight:600}";

fn looks_numeric(s: &str) -> bool {
    let t = s.trim_start_matches(['+', '−', '-']);
    t.chars().next().is_some_and(|c| c.is_ascii_digit())
}

impl Doc {
    /// A new report with a title.
    #[must_use]
    pub fn new(title: impl Into<String>) -> Self {
        Self {
            title: title.into(),
            blocks: Vec::new(),
        }
    }

    /// Appends a block.
    pub fn push(&mut self, b: Block) {
        self.blocks.push(b);
    }

    /// Every figure of the report, in order (including those inside collapsed sections).
    #[must_use]
    pub fn figures(&self) -> Vec<&str> {
        fn walk<'a>(bs: &'a [Block], out: &mut Vec<&'a str>) {
            for b in bs {
                match b {
                    Block::Figure { stem, .. } => out.push(stem),
                    Block::Details(_, inner) => walk(inner, out),
                    _ => {}
                }
            }
        }
        let mut out = Vec::new();
        walk(&self.blocks, &mut out);
        out
    }

    /// The report as one self-contained HTML document.
    #[must_use]
    pub fn html(&self) -> String {
        let mut o = format!(
            "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n<title>{}</title>\n<style>{STYLE}</style>\n</head>\n<body>\n<h1>{}</h1>\n",
            esc(&self.title),
            inline_html(&self.title)
        );
        let mut n_fig = 0;
        html_blocks(&self.blocks, &mut o, &mut n_fig);
        o.push_str("</body>\n</html>\n");
        o
    }

    /// The report as Markdown; figures link `<stem>.svg` beside the file.
    #[must_use]
    pub fn markdown(&self) -> String {
        let mut o = format!("# {}\n\n", self.title);
        let mut n_fig = 0;
        md_blocks(&self.blocks, &mut o, &mut n_fig);
        o
    }
}

fn html_blocks(blocks: &[Block], o: &mut String, n_fig: &mut usize) {
    for b in blocks {
        match b {
            Block::Heading(l, t) => {
                let l = (*l).clamp(2, 4);
                let _ = writeln!(o, "<h{l}>{}</h{l}>", inline_html(t));
            }
            Block::Para(t) => {
                let _ = writeln!(o, "<p>{}</p>", inline_html(t));
            }
            Block::List(items) => {
                o.push_str("<ul>\n");
                for i in items {
                    let _ = writeln!(o, "<li>{}</li>", inline_html(i));
                }
                o.push_str("</ul>\n");
            }
            Block::Table {
                caption,
                head,
                rows,
            } => {
                o.push_str("<table>\n");
                if !caption.is_empty() {
                    let _ = writeln!(o, "<caption>{}</caption>", inline_html(caption));
                }
                o.push_str("<thead><tr>");
                for h in head {
                    let _ = write!(o, "<th>{}</th>", inline_html(h));
                }
                o.push_str("</tr></thead>\n<tbody>\n");
                for r in rows {
                    o.push_str("<tr>");
                    for (k, c) in r.iter().enumerate() {
                        if k > 0 && looks_numeric(c) {
                            let _ = write!(o, "<td class=\"n\">{}</td>", inline_html(c));
                        } else {
                            let _ = write!(o, "<td>{}</td>", inline_html(c));
                        }
                    }
                    o.push_str("</tr>\n");
                }
                o.push_str("</tbody>\n</table>\n");
            }
            Block::Figure { stem, svg, caption } => {
                *n_fig += 1;
                let _ = writeln!(
                    o,
                    "<figure id=\"{}\">\n{}\n<figcaption>Figure {}. {}</figcaption>\n</figure>",
                    esc(stem),
                    svg_body(svg).trim_end(),
                    n_fig,
                    inline_html(caption)
                );
            }
            Block::Code(t) => {
                let _ = writeln!(o, "<pre>{}</pre>", esc(t));
            }
            Block::Details(summary, inner) => {
                let _ = writeln!(o, "<details>\n<summary>{}</summary>", inline_html(summary));
                html_blocks(inner, o, n_fig);
                o.push_str("</details>\n");
            }
        }
    }
}

fn md_blocks(blocks: &[Block], o: &mut String, n_fig: &mut usize) {
    for b in blocks {
        match b {
            Block::Heading(l, t) => {
                let l = usize::from((*l).clamp(2, 4));
                let _ = writeln!(o, "{} {t}\n", "#".repeat(l));
            }
            Block::Para(t) => {
                let _ = writeln!(o, "{t}\n");
            }
            Block::List(items) => {
                for i in items {
                    let _ = writeln!(o, "- {i}");
                }
                o.push('\n');
            }
            Block::Table {
                caption,
                head,
                rows,
            } => {
                if !caption.is_empty() {
                    let _ = writeln!(o, "**{caption}**\n");
                }
                let _ = writeln!(
                    o,
                    "| {} |",
                    head.iter()
                        .map(|h| cell_md(h))
                        .collect::<Vec<_>>()
                        .join(" | ")
                );
                let _ = writeln!(o, "|{}|", vec!["---"; head.len()].join("|"));
                for r in rows {
                    let _ = writeln!(
                        o,
                        "| {} |",
                        r.iter().map(|c| cell_md(c)).collect::<Vec<_>>().join(" | ")
                    );
                }
                o.push('\n');
            }
            Block::Figure { stem, caption, .. } => {
                *n_fig += 1;
                let _ = writeln!(o, "![Figure {n_fig}]({stem}.svg)\n");
                let _ = writeln!(o, "*Figure {n_fig}. {caption}*\n");
            }
            Block::Code(t) => {
                let _ = writeln!(o, "```toml\n{}\n```\n", t.trim_end());
            }
            Block::Details(summary, inner) => {
                let _ = writeln!(o, "**{summary}**\n");
                md_blocks(inner, o, n_fig);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Doc {
        let mut d = Doc::new("A <report> & `code`");
        d.push(Block::Heading(2, "Metrics".into()));
        d.push(Block::Table {
            caption: "t".into(),
            head: vec!["a".into(), "b|c".into()],
            rows: vec![vec!["x".into(), num(f64::NAN, 3)]],
        });
        d.push(Block::Details(
            "more".into(),
            vec![Block::Figure {
                stem: "fig".into(),
                svg: "<?xml version=\"1.0\"?>\n<svg width=\"10\" height=\"10\"></svg>".into(),
                caption: "c".into(),
            }],
        ));
        d
    }

    #[test]
    fn html_is_escaped_self_contained_and_has_every_figure() {
        let d = sample();
        let h = d.html();
        assert!(h.contains("<h1>A &lt;report&gt; &amp; <code>code</code></h1>"));
        assert!(h.contains("<figure id=\"fig\">\n<svg width"));
        assert!(!h.contains("<?xml"));
        assert!(!h.contains("http://") || h.contains("xmlns"));
        assert!(!h.contains("<script"));
        assert_eq!(d.figures(), vec!["fig"]);
    }

    #[test]
    fn markdown_links_figures_and_escapes_cells() {
        let m = sample().markdown();
        assert!(m.contains("![Figure 1](fig.svg)"));
        assert!(m.contains("*Figure 1. c*"));
        assert!(m.contains("| a | b\\|c |"));
        assert!(m.contains("| x | — |"));
        assert!(!m.contains("NaN"));
    }

    #[test]
    fn numbers_and_dashes() {
        assert_eq!(num(1.23456, 3), "1.235");
        assert_eq!(num(1.5e-5, 2), "1.50e-5");
        assert_eq!(num(f64::INFINITY, 2), "—");
        assert_eq!(num(f64::NAN, 2), "—");
        assert_eq!(sig(0.003_612, 2), "0.0036");
        assert_eq!(sig(0.0684, 2), "0.068");
        assert_eq!(sig(12.34, 3), "12.3");
        assert_eq!(sig(1234.4, 2), "1234");
        assert_eq!(sig(2.5e-6, 2), "2.5e-6");
        assert_eq!(sig(0.0, 2), "0");
    }
}
