//! The report in a real browser: headless Chromium loads it from disk; every image must render
//! with a non-zero size and the page must log nothing to the console. A screenshot of the first
//! screen is kept in `target/test-artifacts/`.
//!
//! Chromium is Debian's `chromium` package; `.ci/run` installs it. Without it the test fails
//! under CI (`CI` set) and is skipped, saying so, elsewhere.

use std::path::Path;
use std::process::Command;

#[path = "common/cli.rs"]
mod cli;

fn chromium() -> Option<&'static str> {
    ["chromium", "chromium-browser"].into_iter().find(|c| {
        Command::new(c)
            .arg("--version")
            .output()
            .is_ok_and(|o| o.status.success())
    })
}

fn headless(browser: &str, profile: &Path) -> Command {
    let mut c = Command::new(browser);
    c.args([
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--allow-file-access-from-files",
        "--enable-logging=stderr",
        "--v=0",
        "--virtual-time-budget=10000",
    ]);
    c.arg(format!("--user-data-dir={}", profile.display()));
    c
}

#[test]
fn the_report_renders_in_chromium() {
    let Some(browser) = chromium() else {
        assert!(
            std::env::var_os("CI").is_none(),
            "chromium is not installed (CI installs Debian's chromium)"
        );
        eprintln!("skipped: chromium is not installed");
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let base = dir.path();
    let out = base.join("report");
    cli::biovib_ok(&["report", "--out", out.to_str().unwrap()]);
    // A copy of the page with a check that reports every image's rendered size into the DOM.
    let html = std::fs::read_to_string(out.join("index.html")).unwrap();
    let probe = "<script>window.addEventListener('load', () => { const imgs = [...document.images]; \
        const ok = imgs.filter(i => i.complete && i.naturalWidth > 0 && i.getBoundingClientRect().width > 0).length; \
        const p = document.createElement('pre'); p.id = 'check'; p.textContent = `images=${imgs.length} rendered=${ok}`; \
        document.body.appendChild(p); });</script></body>";
    std::fs::write(out.join("check.html"), html.replace("</body>", probe)).unwrap();
    let dom = headless(browser, &base.join("profile-dom"))
        .arg("--dump-dom")
        .arg(format!("file://{}", out.join("check.html").display()))
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&dom.stdout);
    // Every image the report wrote (at least four per model) is shown.
    let expected = std::fs::read_dir(&out)
        .unwrap()
        .filter(|e| {
            e.as_ref()
                .unwrap()
                .path()
                .extension()
                .is_some_and(|x| x == "svg")
        })
        .count();
    assert!(expected >= 4 * models::catalog().len());
    assert!(
        text.contains(&format!("images={expected} rendered={expected}")),
        "not every image rendered: {}",
        text.split("id=\"check\">")
            .nth(1)
            .unwrap_or("no check output")
            .split('<')
            .next()
            .unwrap_or("")
    );
    // The report itself logs nothing to the console.
    let shot_dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/test-artifacts");
    std::fs::create_dir_all(&shot_dir).unwrap();
    let shot = shot_dir.join("report-first-screen.png");
    let page = headless(browser, &base.join("profile-shot"))
        .arg("--window-size=1100,1400")
        .arg(format!("--screenshot={}", shot.display()))
        .arg(format!("file://{}", out.join("index.html").display()))
        .output()
        .unwrap();
    let log = String::from_utf8_lossy(&page.stderr);
    let console: Vec<&str> = log.lines().filter(|l| l.contains("CONSOLE")).collect();
    assert!(console.is_empty(), "console messages: {console:?}");
    assert!(
        std::fs::metadata(&shot)
            .map(|m| m.len() > 10_000)
            .unwrap_or(false),
        "no screenshot"
    );
}
