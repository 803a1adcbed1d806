//! Tests of the headless-Chromium render check in `common::browser` on small hand-written
//! pages: figures drawn or not, broken and external images, console errors.
//!
//! They need Debian's `chromium` package. Without it they skip with one line, unless
//! `ROBOSALMON_REQUIRE_BROWSER=1` (set by `.ci/run`), which turns the skip into a failure.

use crate::common;

use common::browser::{render_check, require_chromium, RenderCheck};

/// A one-by-one PNG, for an image that is carried inside the page.
const PIXEL_PNG: &str = "iVBORw0KGgoAAAANSUhEUgAAAAEAAAABCAYAAAAfFcSJAAAADUlEQVR42mNkYPhfDwAChwGA60e6kgAAAABJRU5ErkJggg==";

/// A complete page with `title` and `body`.
fn page(title: &str, body: &str) -> String {
    format!(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <title>{title}</title>\n</head>\n<body>\n{body}\n</body>\n</html>\n"
    )
}

/// A figure holding a small inline SVG line plot.
fn svg_figure(caption: &str) -> String {
    format!(
        "<figure><svg xmlns=\"http://www.w3.org/2000/svg\" width=\"120\" height=\"80\" \
         viewBox=\"0 0 120 80\"><polyline points=\"0,80 40,20 80,60 120,0\" fill=\"none\" \
         stroke=\"black\"/></svg><figcaption>{caption}</figcaption></figure>"
    )
}

/// Writes `html` as `report.html` in a fresh folder (kept alive by the returned guard) and
/// checks it; `None` when the browser checks are skipped.
fn check(test: &str, html: &str) -> Option<RenderCheck> {
    require_chromium(test)?;
    let dir = tempfile::tempdir().expect("temporary folder");
    let path = dir.path().join("report.html");
    std::fs::write(&path, html).expect("write the page");
    let started = std::time::Instant::now();
    let found = render_check(&path).unwrap_or_else(|e| panic!("{test}: {e}"));
    eprintln!(
        "{test}: render_check took {:.2?}: {found:?}",
        started.elapsed()
    );
    Some(found)
}

#[test]
fn good_page_draws_every_figure_without_errors() {
    let html = page(
        "Good report",
        &format!(
            "<h1>Two plots</h1>\n{}\n{}",
            svg_figure("first"),
            svg_figure("second")
        ),
    );
    let Some(r) = check("good_page", &html) else {
        return;
    };
    assert_eq!(r.figures, 2, "{r:?}");
    assert_eq!(r.drawn, 2, "{r:?}");
    assert_eq!((r.images, r.broken_images), (0, 0), "{r:?}");
    assert!(r.console_errors.is_empty(), "{r:?}");
    assert_eq!(r.title, "Good report");
    assert!(r.is_clean(), "{r:?}");
}

#[test]
fn missing_image_is_broken_and_reported() {
    let html = page(
        "Missing image",
        "<figure><img src=\"missing.png\" alt=\"plot\"><figcaption>gone</figcaption></figure>",
    );
    let Some(r) = check("missing_image", &html) else {
        return;
    };
    assert_eq!(r.figures, 1, "{r:?}");
    assert_eq!(r.drawn, 0, "{r:?}");
    assert_eq!((r.images, r.broken_images), (1, 1), "{r:?}");
    assert!(
        r.console_errors.iter().any(|e| e.contains("missing.png")),
        "{r:?}"
    );
    assert!(!r.is_clean());
}

#[test]
fn console_error_is_reported() {
    let html = page(
        "Console error",
        &format!(
            "{}\n<script>console.log(\"fine\"); console.error(\"boom\");</script>",
            svg_figure("plot")
        ),
    );
    let Some(r) = check("console_error", &html) else {
        return;
    };
    assert_eq!((r.figures, r.drawn), (1, 1), "{r:?}");
    assert!(r.console_errors.iter().any(|e| e == "boom"), "{r:?}");
    assert!(
        !r.console_errors.iter().any(|e| e.contains("fine")),
        "{r:?}"
    );
}

#[test]
fn uncaught_exception_is_reported_once() {
    let html = page(
        "Uncaught",
        &format!("{}\n<script>notDefined();</script>", svg_figure("plot")),
    );
    let Some(r) = check("uncaught_exception", &html) else {
        return;
    };
    let uncaught: Vec<&String> = r
        .console_errors
        .iter()
        .filter(|e| e.contains("notDefined"))
        .collect();
    assert_eq!(uncaught.len(), 1, "{r:?}");
    assert!(uncaught[0].starts_with("Uncaught"), "{r:?}");
}

#[test]
fn external_image_is_broken() {
    let html = page(
        "External image",
        &format!(
            "{}\n<img src=\"http://example.invalid/x.png\" alt=\"remote\">",
            svg_figure("plot")
        ),
    );
    let Some(r) = check("external_image", &html) else {
        return;
    };
    assert_eq!((r.figures, r.drawn), (1, 1), "{r:?}");
    assert_eq!((r.images, r.broken_images), (1, 1), "{r:?}");
    assert!(!r.is_clean());
}

#[test]
fn embedded_image_draws_and_empty_or_hidden_svg_does_not() {
    let html = page(
        "Mixed",
        &format!(
            "<figure><img src=\"data:image/png;base64,{PIXEL_PNG}\" alt=\"pixel\"></figure>\n\
             <figure><svg width=\"100\" height=\"100\"></svg></figure>\n\
             <figure><svg width=\"100\" height=\"100\" style=\"display:none\">\
             <rect width=\"10\" height=\"10\"/></svg></figure>"
        ),
    );
    let Some(r) = check("embedded_image", &html) else {
        return;
    };
    assert_eq!((r.figures, r.drawn), (3, 1), "{r:?}");
    assert_eq!((r.images, r.broken_images), (1, 0), "{r:?}");
    assert!(r.console_errors.is_empty(), "{r:?}");
}

#[test]
fn files_beside_the_report_do_not_count() {
    let Some(_) = require_chromium("files_beside_the_report") else {
        return;
    };
    let dir = tempfile::tempdir().expect("temporary folder");
    std::fs::write(
        dir.path().join("plot.svg"),
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"10\" height=\"10\">\
         <rect width=\"10\" height=\"10\"/></svg>",
    )
    .expect("write the image");
    let path = dir.path().join("report.html");
    std::fs::write(
        &path,
        page(
            "Beside",
            "<figure><img src=\"plot.svg\" alt=\"plot\"></figure>",
        ),
    )
    .expect("write the page");
    let r = render_check(&path).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!((r.figures, r.drawn, r.broken_images), (1, 0, 1), "{r:?}");
}

#[test]
fn an_empty_chart_with_background_axes_and_labels_is_not_drawn() {
    // What plotters writes for a chart with no data: a white background rectangle over the
    // whole plot, two axis lines, tick marks and labels. It must not count as drawn.
    let empty = "<figure id=\"empty\"><svg xmlns=\"http://www.w3.org/2000/svg\" width=\"200\" \
        height=\"120\" viewBox=\"0 0 200 120\"><rect x=\"0\" y=\"0\" width=\"200\" height=\"120\" \
        fill=\"#FFFFFF\"/><polyline points=\"30,10 30,100\" stroke=\"black\"/>\
        <polyline points=\"30,100 190,100\" stroke=\"black\"/><line x1=\"60\" y1=\"100\" x2=\"60\" \
        y2=\"104\" stroke=\"black\"/><text x=\"100\" y=\"115\">time (s)</text>\
        <text x=\"5\" y=\"60\">speed (m/s)</text></svg><figcaption>no data</figcaption></figure>";
    let full = "<figure id=\"full\"><svg xmlns=\"http://www.w3.org/2000/svg\" width=\"200\" \
        height=\"120\" viewBox=\"0 0 200 120\"><rect x=\"0\" y=\"0\" width=\"200\" height=\"120\" \
        fill=\"#FFFFFF\"/><polyline points=\"30,100 80,40 130,60 190,20\" fill=\"none\" \
        stroke=\"blue\"/><polyline points=\"30,100 80,80 190,70\" fill=\"none\" stroke=\"red\"/>\
        <text x=\"150\" y=\"15\">tendon</text><circle cx=\"50\" cy=\"50\" r=\"2\"/></svg>\
        <figcaption>two series</figcaption></figure>";
    let html = page("Empty chart", &format!("{empty}\n{full}"));
    let Some(r) = check("empty_chart", &html) else {
        return;
    };
    assert_eq!((r.figures, r.drawn), (2, 1), "{r:?}");
    let e = r.figure("empty").unwrap();
    assert_eq!((e.series, e.marks), (0, 0), "{r:?}");
    assert!(e.has_text("time (s)") && e.has_text("speed (m/s)"), "{r:?}");
    let f = r.figure("full").unwrap();
    assert_eq!((f.series, f.marks), (2, 1), "{r:?}");
    assert!(f.has_text("tendon"), "{r:?}");
    assert!(!r.is_clean(), "an empty chart makes the page unclean");
}
