//! Checks that a self-contained HTML report renders, by opening it in headless Chromium.
//!
//! [`render_check`] copies the report on its own into a fresh temporary folder (so any
//! reference to a file next to it shows up as broken), injects two small scripts, loads it with
//! `chromium --headless --dump-dom` with name resolution disabled (so anything fetched from the
//! network shows up as broken too) and reads back what the scripts found:
//!
//! * a hook at the top of `<head>` wraps `console.error` and listens for uncaught errors,
//!   unhandled promise rejections and resources that fail to load, before any script of the
//!   page runs;
//! * a collector just before `</body>` waits for `load` (plus a short grace period for drawing
//!   deferred by the page), counts figures, drawn figures, images and broken images, and writes
//!   the result as JSON into `<pre id="render-check">`.
//!
//! Chromium's stderr is scanned too, for page console messages that are errors. Chromium logs
//! every console message of an ordinary page at `INFO` level whatever its JavaScript level, so
//! on stderr only `Uncaught …`, `Failed to load resource…` and `net::ERR_…` messages (or any
//! logged at `ERROR` by another Chromium version) can be told apart; the hook is what catches
//! `console.error`. Chromium's own noise (D-Bus, GPU, sandbox, fontconfig) is ignored.
//!
//! Chromium is found through `ROBOSALMON_CHROMIUM`, else `chromium`, else `chromium-browser` on
//! `PATH` ([`chromium`]); CI installs Debian's `chromium` package.

use std::ffi::OsString;
use std::fmt::Write as _;
use std::fs::File;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::{Mutex, PoisonError};
use std::time::{Duration, Instant};

/// The longest one Chromium run may take before it is killed and the check fails.
pub const TIMEOUT: Duration = Duration::from_secs(60);

/// What to tell someone who has no Chromium.
pub const MISSING: &str = "headless Chromium not found: install Debian's `chromium` package \
     (`apt-get install chromium`; CI installs it), or point ROBOSALMON_CHROMIUM at a Chromium \
     binary";

/// Flags for every run, besides `--user-data-dir` and `--dump-dom <url>`.
const FLAGS: &[&str] = &[
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--disable-extensions",
    "--disable-dev-shm-usage",
    // No name resolves, so a report that reaches for the network fails fast and the same
    // way everywhere, with or without network access.
    "--host-resolver-rules=MAP * ~NOTFOUND",
    "--enable-logging=stderr",
    "--v=0",
    "--virtual-time-budget=5000",
];

/// One Chromium at a time: they are heavy, and tests run in parallel.
static ONE_AT_A_TIME: Mutex<()> = Mutex::new(());

/// Injected first in `<head>`: records errors from the moment the page starts.
const HOOK: &str = r#"<script>/* render-check hook */(function () {
  var errs = window.__renderCheckErrors = [];
  function text(a) {
    try {
      if (a instanceof Error) { return String(a.stack || a); }
      if (typeof a === 'string') { return a; }
      if (a !== null && typeof a === 'object') { return JSON.stringify(a); }
      return String(a);
    } catch (e) { return String(a); }
  }
  var original = console.error;
  console.error = function () {
    errs.push(Array.prototype.map.call(arguments, text).join(' '));
    return original.apply(console, arguments);
  };
  window.addEventListener('error', function (ev) {
    var t = ev.target;
    if (t && t !== window && t.nodeType === 1) {
      errs.push('Failed to load resource: <' + t.tagName.toLowerCase() + '> ' +
        (t.currentSrc || t.src || t.href || ''));
    } else {
      errs.push(String(ev.message || ev.error || 'error') +
        (ev.filename ? ' (' + ev.filename + ':' + ev.lineno + ')' : ''));
    }
  }, true);
  window.addEventListener('unhandledrejection', function (ev) {
    errs.push('Uncaught (in promise) ' + text(ev.reason));
  });
})();</script>"#;

/// Injected just before `</body>`: counts what rendered, once the page has loaded.
const COLLECTOR: &str = r#"<script>/* render-check collector */(function () {
  function collect() {
    var r = { figures: 0, drawn: 0, details: [], images: 0, broken_images: 0, title: document.title,
      console_errors: window.__renderCheckErrors || ['render-check: the hook script did not run'] };
    try {
      var some = Array.prototype.some;
      var figs = document.querySelectorAll('figure');
      r.figures = figs.length;
      for (var i = 0; i < figs.length; i++) {
        var d = { id: figs[i].id || '', texts: [], series: 0, marks: 0 };
        var svgs = figs[i].querySelectorAll('svg');
        for (var k = 0; k < svgs.length; k++) {
          var s = svgs[k];
          var b = s.getBoundingClientRect();
          if (!(b.width > 0 && b.height > 0)) { continue; }
          var area = b.width * b.height;
          var texts = s.querySelectorAll('text');
          for (var t = 0; t < texts.length; t++) {
            var tx = (texts[t].textContent || '').trim();
            if (tx) { d.texts.push(tx); }
          }
          // A data series: a polyline or path through three or more distinct points that
          // the browser actually lays out (axes, ticks and grid lines are two-point lines).
          var lines = s.querySelectorAll('polyline, path, polygon');
          for (var l = 0; l < lines.length; l++) {
            var el = lines[l], pts = [];
            if (el.tagName.toLowerCase() === 'path') {
              var nums = (el.getAttribute('d') || '').match(/-?[0-9.]+(e-?[0-9]+)?/gi) || [];
              for (var n = 0; n + 1 < nums.length; n += 2) { pts.push(nums[n] + ',' + nums[n + 1]); }
            } else {
              var ps = el.points;
              for (var q = 0; ps && q < ps.numberOfItems; q++) {
                var pt = ps.getItem(q); pts.push(pt.x + ',' + pt.y);
              }
            }
            var distinct = {}, count = 0;
            for (var m = 0; m < pts.length; m++) { if (!distinct[pts[m]]) { distinct[pts[m]] = 1; count++; } }
            var bb = el.getBoundingClientRect();
            if (count >= 3 && (bb.width > 0 || bb.height > 0)) { d.series++; }
          }
          // Marks: circles, and rectangles smaller than a tenth of the plot (a background
          // or a plot frame is not a mark).
          var shapes = s.querySelectorAll('circle, ellipse, rect');
          for (var c = 0; c < shapes.length; c++) {
            var sb = shapes[c].getBoundingClientRect();
            if (sb.width * sb.height > 0 && sb.width * sb.height < area / 10) { d.marks++; }
          }
        }
        r.details.push(d);
        var svg = d.series > 0 || d.marks > 0;
        var img = some.call(figs[i].querySelectorAll('img'), function (m) {
          return m.complete && m.naturalWidth > 0;
        });
        if (svg || img) { r.drawn++; }
      }
      var imgs = document.images;
      r.images = imgs.length;
      for (var j = 0; j < imgs.length; j++) {
        if (!imgs[j].complete || imgs[j].naturalWidth === 0) { r.broken_images++; }
      }
    } catch (e) {
      r.console_errors.push('render-check: collector failed: ' + e);
    }
    var pre = document.createElement('pre');
    pre.id = 'render-check';
    pre.textContent = JSON.stringify(r).replace(/[^\x20-\x7e]/g, function (c) {
      return '\\u' + ('0000' + c.charCodeAt(0).toString(16)).slice(-4);
    });
    (document.body || document.documentElement).appendChild(pre);
  }
  window.addEventListener('load', function () { setTimeout(collect, 100); });
})();</script>"#;

/// What [`render_check`] found in a page.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RenderCheck {
    /// `<figure>` elements.
    pub figures: usize,
    /// Figures that show data: an inline `<svg>` of non-zero size with a data series (a
    /// polyline, path or polygon through three or more distinct points) or a mark (a circle,
    /// or a rectangle smaller than a tenth of the plot: not its background or frame), or an
    /// `<img>` that loaded. An empty chart (background, axes, labels) is not drawn.
    pub drawn: usize,
    /// Per figure, in order: what its SVG shows.
    pub details: Vec<FigureDetail>,
    /// `<img>` elements anywhere in the page.
    pub images: usize,
    /// Images that did not load (`!complete || naturalWidth == 0`).
    pub broken_images: usize,
    /// `console.error` calls, uncaught errors and rejections, and resources that failed to
    /// load, from the page and from Chromium's stderr (without repeats).
    pub console_errors: Vec<String>,
    /// `document.title`.
    pub title: String,
}

/// What one figure's inline SVG shows, as laid out by the browser.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FigureDetail {
    /// The figure's `id`.
    pub id: String,
    /// The text of every `<text>` element (axis labels, tick labels, legend entries, titles).
    pub texts: Vec<String>,
    /// Data series: polylines, paths and polygons through three or more distinct points.
    pub series: usize,
    /// Marks: circles and small rectangles.
    pub marks: usize,
}

impl FigureDetail {
    /// Whether some text element reads exactly `t` (trimmed).
    pub fn has_text(&self, t: &str) -> bool {
        self.texts.iter().any(|x| x == t)
    }
}

impl RenderCheck {
    /// The details of the figure with id `id`.
    pub fn figure(&self, id: &str) -> Option<&FigureDetail> {
        self.details.iter().find(|d| d.id == id)
    }

    /// True when there is a figure, every figure drew, no image is broken and nothing was
    /// reported as an error.
    pub fn is_clean(&self) -> bool {
        self.figures > 0
            && self.drawn == self.figures
            && self.broken_images == 0
            && self.console_errors.is_empty()
    }
}

/// The Chromium to run: `ROBOSALMON_CHROMIUM` (a path, or a name looked up on `PATH`) when it
/// is set, else `chromium`, else `chromium-browser` on `PATH`; `None` when none is installed.
pub fn chromium() -> Option<PathBuf> {
    match std::env::var_os("ROBOSALMON_CHROMIUM") {
        Some(v) if !v.is_empty() => executable(Path::new(&v)),
        _ => ["chromium", "chromium-browser"]
            .iter()
            .find_map(|name| executable(Path::new(name))),
    }
}

/// `p` if it is an executable file, or, for a bare name, the first executable of that name on
/// `PATH`.
fn executable(p: &Path) -> Option<PathBuf> {
    if p.components().count() > 1 {
        return is_executable(p).then(|| p.to_path_buf());
    }
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path)
        .map(|dir| dir.join(p))
        .find(|candidate| is_executable(candidate))
}

/// Whether `p` is a file that may be run.
fn is_executable(p: &Path) -> bool {
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        p.metadata()
            .is_ok_and(|m| m.is_file() && m.permissions().mode() & 0o111 != 0)
    }
    #[cfg(not(unix))]
    {
        p.is_file()
    }
}

/// For a test that needs Chromium: its path, or `None` when it is missing. A missing Chromium
/// skips the browser checks with one line per test binary, unless `ROBOSALMON_REQUIRE_BROWSER=1`
/// (CI sets it), which makes it a failure.
///
/// # Panics
/// When Chromium is missing and `ROBOSALMON_REQUIRE_BROWSER` is `1`, with [`MISSING`].
pub fn require_chromium(test: &str) -> Option<PathBuf> {
    static SKIP_NOTE: std::sync::Once = std::sync::Once::new();
    if let Some(path) = chromium() {
        return Some(path);
    }
    if std::env::var_os("ROBOSALMON_REQUIRE_BROWSER").is_some_and(|v| v == "1") {
        panic!("{test}: {MISSING} (ROBOSALMON_REQUIRE_BROWSER=1)");
    }
    // Written to the stderr stream itself, not through `eprintln!`, which the test harness
    // captures and hides for a passing test.
    SKIP_NOTE.call_once(|| {
        use std::io::Write;
        let _ = writeln!(
            std::io::stderr(),
            "skipped: browser checks (no headless Chromium found; install Debian's `chromium` to run them)"
        );
    });
    None
}

/// Opens `html` (a file path) in headless Chromium and returns what it found.
///
/// The report is copied alone into a temporary folder first, and name resolution is off, so
/// anything it does not carry inside itself counts as a broken image or a console error.
/// Fails when Chromium is missing, fails, takes longer than [`TIMEOUT`], or the page never
/// reported back (it did not finish loading, or blocked the injected scripts).
pub fn render_check(html: &Path) -> Result<RenderCheck, String> {
    let browser = chromium().ok_or_else(|| MISSING.to_string())?;
    let page = std::fs::read_to_string(html).map_err(|e| format!("{}: {e}", html.display()))?;
    let tmp = tempfile::Builder::new()
        .prefix("render-check-")
        .tempdir()
        .map_err(|e| format!("render_check: temporary folder: {e}"))?;
    let io = |p: &Path, e: std::io::Error| format!("render_check: {}: {e}", p.display());
    let site = tmp.path().join("page");
    let profile = tmp.path().join("profile");
    for d in [&site, &profile] {
        std::fs::create_dir(d).map_err(|e| io(d, e))?;
    }
    let copy = site.join("index.html");
    std::fs::write(&copy, inject(&page)).map_err(|e| io(&copy, e))?;
    let dom_path = tmp.path().join("dom.html");
    let log_path = tmp.path().join("chromium.log");
    let dom_file = File::create(&dom_path).map_err(|e| io(&dom_path, e))?;
    let log_file = File::create(&log_path).map_err(|e| io(&log_path, e))?;

    let mut user_data_dir = OsString::from("--user-data-dir=");
    user_data_dir.push(profile.as_os_str());
    let mut cmd = Command::new(&browser);
    cmd.args(FLAGS)
        .arg(user_data_dir)
        .arg("--dump-dom")
        .arg(file_url(&copy))
        .stdin(Stdio::null())
        .stdout(dom_file)
        .stderr(log_file);
    #[cfg(unix)]
    {
        use std::os::unix::process::CommandExt;
        // Its own process group, so a hung run can be killed with all its helper processes.
        cmd.process_group(0);
    }

    let status = {
        let _one = ONE_AT_A_TIME.lock().unwrap_or_else(PoisonError::into_inner);
        let mut child = cmd
            .spawn()
            .map_err(|e| format!("render_check: cannot run {}: {e}", browser.display()))?;
        wait_or_kill(&mut child, TIMEOUT)
            .map_err(|e| format!("render_check: {}: {e}", browser.display()))?
    };

    let log = String::from_utf8_lossy(&std::fs::read(&log_path).unwrap_or_default()).into_owned();
    let console = console_errors(&log);
    let Some(status) = status else {
        return Err(format!(
            "render_check: {}: Chromium did not finish within {} s and was killed{}",
            html.display(),
            TIMEOUT.as_secs(),
            listing(&console)
        ));
    };
    if !status.success() {
        return Err(format!(
            "render_check: {}: Chromium failed ({status}); its stderr ends:\n{}",
            html.display(),
            tail(&log, 20)
        ));
    }
    let dom = String::from_utf8_lossy(&std::fs::read(&dom_path).map_err(|e| io(&dom_path, e))?)
        .into_owned();
    let Some(json) = extract_result(&dom) else {
        return Err(format!(
            "render_check: {}: the page never reported back (no <pre id=\"render-check\"> in \
             the dumped DOM: it did not finish loading within the virtual time budget, or a \
             Content-Security-Policy blocked the injected scripts){}",
            html.display(),
            listing(&console)
        ));
    };
    let mut check = parse_result(&json).map_err(|e| {
        format!(
            "render_check: {}: unreadable result {json:?}: {e}",
            html.display()
        )
    })?;
    for message in console {
        let known = check
            .console_errors
            .iter()
            .any(|seen| seen.starts_with(message.text.as_str()));
        if !known {
            check.console_errors.push(message.to_string());
        }
    }
    Ok(check)
}

/// Waits for `child`, killing it (and its process group) once `limit` has passed:
/// `Ok(None)` when it had to be killed.
fn wait_or_kill(child: &mut Child, limit: Duration) -> std::io::Result<Option<ExitStatus>> {
    let start = Instant::now();
    loop {
        if let Some(status) = child.try_wait()? {
            return Ok(Some(status));
        }
        if start.elapsed() >= limit {
            #[cfg(unix)]
            {
                // The group was made for this child alone (`process_group(0)`).
                let _ = Command::new("kill")
                    .args(["-KILL", "--", &format!("-{}", child.id())])
                    .stdout(Stdio::null())
                    .stderr(Stdio::null())
                    .status();
            }
            let _ = child.kill();
            let _ = child.wait();
            return Ok(None);
        }
        std::thread::sleep(Duration::from_millis(25));
    }
}

/// `page` with [`HOOK`] at the top of `<head>` (or as early as can be found) and
/// [`COLLECTOR`] just before the last `</body>` (or at the end).
fn inject(page: &str) -> String {
    // ASCII lower-casing keeps every byte offset.
    let lower = page.to_ascii_lowercase();
    let hook_at = open_tag_end(&lower, "<head")
        .or_else(|| open_tag_end(&lower, "<html"))
        .or_else(|| open_tag_end(&lower, "<!doctype"))
        .unwrap_or(0);
    let body_end = lower.rfind("</body").unwrap_or(page.len()).max(hook_at);
    let mut out = String::with_capacity(page.len() + HOOK.len() + COLLECTOR.len());
    out.push_str(&page[..hook_at]);
    out.push_str(HOOK);
    out.push_str(&page[hook_at..body_end]);
    out.push_str(COLLECTOR);
    out.push_str(&page[body_end..]);
    out
}

/// The offset just after the first `<tag …>` in `lower` (`tag` given as `"<name"`), not
/// counting longer names such as `<header>` for `<head`.
fn open_tag_end(lower: &str, tag: &str) -> Option<usize> {
    let mut from = 0;
    while let Some(i) = lower[from..].find(tag) {
        let start = from + i;
        let after = start + tag.len();
        match lower.as_bytes().get(after) {
            Some(b) if *b == b'>' || b.is_ascii_whitespace() => {
                return lower[after..].find('>').map(|j| after + j + 1);
            }
            _ => from = after,
        }
    }
    None
}

/// A `file://` URL for an absolute path, percent-encoding anything unusual.
fn file_url(path: &Path) -> String {
    let mut url = String::from("file://");
    for b in path.to_string_lossy().bytes() {
        if b.is_ascii_alphanumeric() || b"/-_.~".contains(&b) {
            url.push(char::from(b));
        } else {
            let _ = write!(url, "%{b:02X}");
        }
    }
    url
}

/// The text of the last `<pre id="render-check">` in a dumped DOM, HTML-unescaped.
fn extract_result(dom: &str) -> Option<String> {
    let open = "<pre id=\"render-check\">";
    let start = dom.rfind(open)? + open.len();
    let len = dom[start..].find("</pre>")?;
    Some(unescape(&dom[start..start + len]))
}

/// Undoes the escaping of an HTML serialiser in text.
fn unescape(s: &str) -> String {
    s.replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&quot;", "\"")
        .replace("&#39;", "'")
        .replace("&nbsp;", "\u{a0}")
        .replace("&amp;", "&")
}

/// The collector's JSON as a [`RenderCheck`].
fn parse_result(json: &str) -> Result<RenderCheck, String> {
    let v: serde_json::Value = serde_json::from_str(json).map_err(|e| e.to_string())?;
    let count = |key: &str| {
        v.get(key)
            .and_then(serde_json::Value::as_u64)
            .and_then(|n| usize::try_from(n).ok())
            .ok_or_else(|| format!("no count `{key}`"))
    };
    let console_errors = v
        .get("console_errors")
        .and_then(serde_json::Value::as_array)
        .ok_or("no `console_errors`")?
        .iter()
        .map(|e| e.as_str().map_or_else(|| e.to_string(), str::to_string))
        .collect();
    let details = v
        .get("details")
        .and_then(serde_json::Value::as_array)
        .ok_or("no `details`")?
        .iter()
        .map(|d| {
            let n = |k: &str| {
                d.get(k)
                    .and_then(serde_json::Value::as_u64)
                    .and_then(|n| usize::try_from(n).ok())
                    .ok_or_else(|| format!("a figure without `{k}`"))
            };
            Ok(FigureDetail {
                id: d
                    .get("id")
                    .and_then(serde_json::Value::as_str)
                    .unwrap_or_default()
                    .to_string(),
                texts: d
                    .get("texts")
                    .and_then(serde_json::Value::as_array)
                    .ok_or("a figure without `texts`")?
                    .iter()
                    .filter_map(|t| t.as_str().map(str::to_string))
                    .collect(),
                series: n("series")?,
                marks: n("marks")?,
            })
        })
        .collect::<Result<Vec<_>, String>>()?;
    Ok(RenderCheck {
        figures: count("figures")?,
        drawn: count("drawn")?,
        details,
        images: count("images")?,
        broken_images: count("broken_images")?,
        console_errors,
        title: v
            .get("title")
            .and_then(serde_json::Value::as_str)
            .unwrap_or_default()
            .to_string(),
    })
}

/// A page console message that Chromium logged to stderr.
#[derive(Debug)]
struct ConsoleLine {
    /// The message itself.
    text: String,
    /// Where it came from (`url (line)`), when Chromium said.
    source: Option<String>,
}

impl std::fmt::Display for ConsoleLine {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match &self.source {
            Some(s) => write!(f, "{} (console, {s})", self.text),
            None => write!(f, "{} (console)", self.text),
        }
    }
}

/// The page console messages in Chromium's stderr that are errors.
///
/// Lines look like `[pid:tid:time:INFO:CONSOLE:12] "message", source: file:///… (12)`
/// (older versions: `…:INFO:CONSOLE(12)] …`). Everything else (D-Bus, GPU, sandbox,
/// fontconfig, the launcher script) is Chromium's own noise and is ignored.
fn console_errors(log: &str) -> Vec<ConsoleLine> {
    let mut out = Vec::new();
    for line in log.lines() {
        let Some(tag) = line.find(":CONSOLE") else {
            continue;
        };
        let Some(close) = line[tag..].find("] ") else {
            continue;
        };
        let level = line[..tag].rsplit(':').next().unwrap_or_default();
        let rest = &line[tag + close + 2..];
        let (text, source) = match rest
            .strip_prefix('"')
            .and_then(|r| r.rsplit_once("\", source: "))
        {
            Some((text, source)) => (text.to_string(), Some(source.to_string())),
            None => (rest.to_string(), None),
        };
        let is_error = level == "ERROR"
            || level == "FATAL"
            || text.starts_with("Uncaught")
            || text.starts_with("Failed to load resource")
            || text.contains("net::ERR_");
        if is_error {
            out.push(ConsoleLine { text, source });
        }
    }
    out
}

/// `"; console errors:"` and the messages on their own lines, or nothing when there are none.
fn listing(console: &[ConsoleLine]) -> String {
    if console.is_empty() {
        return String::new();
    }
    let lines: Vec<String> = console.iter().map(|c| format!("  {c}")).collect();
    format!("; console errors:\n{}", lines.join("\n"))
}

/// The last `n` lines of `s`.
fn tail(s: &str, n: usize) -> String {
    let lines: Vec<&str> = s.lines().collect();
    lines[lines.len().saturating_sub(n)..].join("\n")
}
