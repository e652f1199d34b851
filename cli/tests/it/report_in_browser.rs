//! The run's report.html as a lab engineer opens it: `tidebench run` from a fresh folder, the
//! page loaded in headless Chromium, and every figure it shows or links is there and drawn.
//! A copy of the page with a checking script appended (the report itself carries no script)
//! is loaded beside the original, so its relative links resolve the same way; after load, the
//! script measures each inline SVG figure and loads each linked PNG and SVG as an image, and
//! writes what it found into the page, which `--dump-dom` prints.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const CHROMIUM: &str = "/usr/bin/chromium";

/// Appended to the copy of the page: one line per figure, `inline <i> <width>x<height> <lines>`
/// and `link <href> <naturalWidth>x<naturalHeight>` (0x0 when it did not load), then `done`.
const CHECK: &str = r#"<script>
window.addEventListener('load', async () => {
  const out = [];
  document.querySelectorAll('figure > svg').forEach((s, i) => {
    const r = s.getBoundingClientRect();
    const lines = s.querySelectorAll('polyline, circle, path, rect').length;
    out.push(`inline ${i} ${Math.round(r.width)}x${Math.round(r.height)} ${lines}`);
  });
  const hrefs = [...document.querySelectorAll('a[href$=".png"], a[href$=".svg"]')].map(a => a.getAttribute('href'));
  for (const h of hrefs) {
    const img = new Image();
    await new Promise(res => { img.onload = res; img.onerror = res; img.src = h; });
    out.push(`link ${h} ${img.naturalWidth}x${img.naturalHeight}`);
  }
  const pre = document.createElement('pre');
  pre.id = 'figure-check';
  pre.textContent = out.join('\n') + '\ndone';
  document.body.appendChild(pre);
});
</script>"#;

/// Runs `cmd`, killing it after `limit`; returns its stdout, or None when it had to be killed.
fn output_within(mut cmd: Command, limit: Duration) -> Option<(bool, String)> {
    let mut child = cmd
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .ok()?;
    let mut stdout = child.stdout.take()?;
    let reader = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = std::io::Read::read_to_string(&mut stdout, &mut s);
        s
    });
    let start = Instant::now();
    loop {
        if let Ok(Some(status)) = child.try_wait() {
            return Some((status.success(), reader.join().unwrap_or_default()));
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            return None;
        }
        std::thread::sleep(Duration::from_millis(100));
    }
}

/// The DOM of `page` after load and its scripts, from headless Chromium with a fresh profile.
fn dump_dom(page: &Path, profile: &Path) -> String {
    let mut cmd = Command::new(CHROMIUM);
    cmd.args([
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--no-first-run",
        "--allow-file-access-from-files",
        "--virtual-time-budget=20000",
        "--run-all-compositor-stages-before-draw",
    ])
    .arg(format!("--user-data-dir={}", profile.display()))
    .arg("--dump-dom")
    .arg(format!("file://{}", page.display()));
    let (ok, dom) = output_within(cmd, Duration::from_secs(120)).expect("chromium within 2 min");
    assert!(ok, "chromium failed on {}", page.display());
    dom
}

/// Every local file report.html links (href or src), as written in the page.
fn local_links(html: &str) -> Vec<String> {
    let mut out = Vec::new();
    for attr in ["href=\"", "src=\""] {
        for part in html.split(attr).skip(1) {
            let target = part.split('"').next().unwrap_or("");
            if !target.starts_with('#') && !target.contains("://") {
                out.push(target.to_string());
            }
        }
    }
    out
}

/// Runs `tidebench run` from the fresh folder `home`, as a user would; returns the run folder.
fn run_from(home: &Path) -> PathBuf {
    let out = home.join("run");
    let o = Command::new(env!("CARGO_BIN_EXE_tidebench"))
        .current_dir(home)
        .args(["run", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    out
}

#[test]
fn every_figure_of_the_run_report_loads_in_a_browser() {
    if !Path::new(CHROMIUM).is_file() {
        return testkit::require(
            "chromium",
            "/usr/bin/chromium is not installed (apt-get install chromium)",
        );
    }
    let home = testkit::tmp("browser");
    let run = run_from(&home);
    let html = std::fs::read_to_string(run.join("report.html")).unwrap();
    let links = local_links(&html);
    for l in &links {
        let len = std::fs::metadata(run.join(l)).map(|m| m.len()).unwrap_or(0);
        assert!(len > 0, "report.html links {l}, which is missing or empty");
    }
    let figures = links.iter().filter(|l| l.ends_with(".png")).count();
    assert!(figures >= 8, "only {figures} figures linked: {links:?}");
    let checked = run.join("report-checked.html");
    std::fs::write(
        &checked,
        html.replace("</body>", &format!("{CHECK}</body>")),
    )
    .unwrap();
    let dom = dump_dom(&checked, &home.join("profile"));
    let report = dom
        .split("<pre id=\"figure-check\">")
        .nth(1)
        .and_then(|r| r.split("</pre>").next())
        .unwrap_or_else(|| panic!("the check did not run: {:.2000}", dom));
    assert!(report.ends_with("done"), "{report}");
    let (inline, linked): (Vec<&str>, Vec<&str>) = report
        .lines()
        .filter(|l| *l != "done")
        .partition(|l| l.starts_with("inline"));
    assert_eq!(inline.len(), figures, "one inline SVG per figure: {report}");
    assert_eq!(
        linked.len(),
        2 * figures,
        "each figure's PNG and SVG: {report}"
    );
    for line in inline.iter().chain(&linked) {
        let (w, h) = drawn_size(line);
        assert!(w > 0 && h > 0, "not drawn: {line}");
    }
    for line in &inline {
        let shapes: u32 = line
            .split(' ')
            .nth(3)
            .and_then(|n| n.parse().ok())
            .unwrap_or(0);
        assert!(shapes > 10, "an empty figure: {line}");
    }
}

/// The `<w>x<h>` of a line of the check's report (0x0 when absent).
fn drawn_size(line: &str) -> (u32, u32) {
    let size = line.split(' ').nth(2).unwrap_or("0x0");
    let (w, h) = size.split_once('x').unwrap_or(("0", "0"));
    (w.parse().unwrap_or(0), h.parse().unwrap_or(0))
}
