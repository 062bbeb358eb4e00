//! The report as a reader sees it (issue 14): `impadm reproduce --quick` opened in headless
//! Chromium. Fails on an image the browser cannot show, a figure of report.json missing from the
//! page, and Markdown left unrendered (backticks, `**`, `_{`) in the rendered text.
//!
//! Chromium is found at `$IMPADM_CHROMIUM`, else `/usr/bin/chromium`, else `chromium` on the
//! `PATH`. Without it the test says so and passes, unless `IMPADM_REQUIRE_BROWSER` is set, as
//! `.ci/run` sets it (after installing Debian's `chromium`), so CI really runs the check.
//! With `IMPADM_SCREENSHOTS=DIR` it also writes screenshots of the top of the page and of each
//! section into DIR.

use std::path::{Path, PathBuf};
use std::process::Command;

fn chromium() -> Option<PathBuf> {
    if let Some(p) = std::env::var_os("IMPADM_CHROMIUM") {
        return Some(PathBuf::from(p));
    }
    let fixed = Path::new("/usr/bin/chromium");
    if fixed.is_file() {
        return Some(fixed.to_path_buf());
    }
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path)
        .map(|d| d.join("chromium"))
        .find(|p| p.is_file())
}

/// Headless Chromium with nothing of its own running: no network besides the page, no GPU, a
/// fresh profile.
fn browser(exe: &Path, profile: &Path) -> Command {
    let mut c = Command::new(exe);
    c.args([
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--hide-scrollbars",
    ])
    .arg(format!("--user-data-dir={}", profile.display()));
    c
}

/// Runs in the page once everything has loaded, and appends its findings as JSON.
const CHECK: &str = r#"<script>
window.addEventListener('load', function () {
  var imgs = Array.prototype.slice.call(document.images);
  var text = document.body.innerText;
  var found = {
    images: imgs.length,
    loaded: imgs.filter(function (i) { return i.complete && i.naturalWidth > 0; })
      .map(function (i) { return i.getAttribute('src'); }),
    broken: imgs.filter(function (i) { return !(i.complete && i.naturalWidth > 0); })
      .map(function (i) { return i.getAttribute('src'); }),
    figures: document.querySelectorAll('figure').length,
    sections: Array.prototype.map.call(document.querySelectorAll('section'),
      function (s) { return s.id; }),
    markdown: ['`', '**', '_{'].filter(function (m) { return text.indexOf(m) >= 0; })
      .map(function (m) {
        var i = text.indexOf(m);
        return m + ' in: ' + text.slice(Math.max(0, i - 60), i + 60);
      })
  };
  var pre = document.createElement('pre');
  pre.id = 'impadm-check';
  pre.textContent = JSON.stringify(found);
  document.body.appendChild(pre);
});
</script>"#;

fn unescape(s: &str) -> String {
    s.replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&quot;", "\"")
        .replace("&#39;", "'")
        .replace("&amp;", "&")
}

#[test]
fn the_report_renders_in_a_browser_with_every_figure() {
    let Some(exe) = chromium() else {
        assert!(
            std::env::var_os("IMPADM_REQUIRE_BROWSER").is_none(),
            "IMPADM_REQUIRE_BROWSER is set but no chromium was found (install Debian's chromium)"
        );
        eprintln!(
            "skipped: no chromium (set IMPADM_CHROMIUM, or apt-get install chromium); .ci/run installs it and runs this check"
        );
        return;
    };
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("report");
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let o = Command::new(env!("CARGO_BIN_EXE_impadm"))
        .args(["reproduce", "--quick", "-q", "--out"])
        .arg(&out)
        .arg("--data")
        .arg(&data)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "reproduce failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
    let html = std::fs::read_to_string(out.join("index.html")).unwrap();
    // The checked copy loads every image at once (the page loads them lazily, on scrolling).
    let checked = html
        .replace(" loading=\"lazy\"", "")
        .replace("</body>", &format!("{CHECK}</body>"));
    assert!(checked.contains("impadm-check"), "no </body> in the page");
    let page = out.join("browser-check.html");
    std::fs::write(&page, checked).unwrap();
    let dom = browser(&exe, &tmp.path().join("profile"))
        .args(["--virtual-time-budget=60000", "--dump-dom"])
        .arg(format!("file://{}", page.display()))
        .output()
        .unwrap();
    let dom_text = String::from_utf8_lossy(&dom.stdout);
    let json = dom_text
        .split_once("<pre id=\"impadm-check\">")
        .and_then(|(_, rest)| rest.split_once("</pre>"))
        .map(|(j, _)| unescape(j))
        .unwrap_or_else(|| {
            panic!(
                "chromium did not run the check (status {}): {}",
                dom.status,
                String::from_utf8_lossy(&dom.stderr)
            )
        });
    let found: serde_json::Value = serde_json::from_str(&json).unwrap();
    let list = |k: &str| -> Vec<String> {
        found[k]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_str().unwrap().to_string())
            .collect()
    };
    assert!(
        list("broken").is_empty(),
        "images the browser cannot show: {:?}",
        list("broken")
    );
    let md = list("markdown");
    assert!(md.is_empty(), "unrendered Markdown: {md:?}");
    let loaded = list("loaded");
    let sections = list("sections");
    let mut figures = 0;
    for s in report["sections"].as_array().unwrap() {
        let id = s["id"].as_str().unwrap();
        assert!(sections.iter().any(|x| x == id), "section {id} not shown");
        for f in s["figures"].as_array().unwrap() {
            let svg = f["svg"].as_str().unwrap();
            assert!(
                loaded.iter().any(|l| l == svg),
                "figure {svg} of section {id} is not shown"
            );
            figures += 1;
        }
    }
    assert!(figures >= 20, "only {figures} figures in report.json");
    assert_eq!(
        found["figures"].as_u64(),
        Some(figures),
        "figures on the page vs report.json"
    );
    if let Some(dir) = std::env::var_os("IMPADM_SCREENSHOTS") {
        screenshots(
            &exe,
            &tmp.path().join("profile"),
            &out,
            &html,
            Path::new(&dir),
        );
    }
}

/// A screenshot of the page's top and one of each section (each section alone on a page of the
/// report's style, as the anchors of one long page do not scroll reliably in headless mode).
fn screenshots(exe: &Path, profile: &Path, out: &Path, html: &str, dir: &Path) {
    std::fs::create_dir_all(dir).unwrap();
    let html = html.replace(" loading=\"lazy\"", "");
    let (head, body) = html.split_once("<body>").unwrap();
    let mut pages = vec![("00-top".to_string(), body.to_string(), 2400)];
    for (i, part) in body.split("<section id=\"").skip(1).enumerate() {
        let id = part.split('"').next().unwrap();
        let section = part.split("</section>").next().unwrap();
        pages.push((
            format!("{:02}-{id}", i + 1),
            format!("<section id=\"{section}</section>"),
            6000,
        ));
    }
    for (name, content, height) in pages {
        let page = out.join(format!("shot-{name}.html"));
        std::fs::write(&page, format!("{head}<body>{content}</body></html>")).unwrap();
        let shot = dir.join(format!("{name}.png"));
        let st = browser(exe, profile)
            .args([
                &format!("--window-size=1280,{height}"),
                "--virtual-time-budget=20000",
            ])
            .arg(format!("--screenshot={}", shot.display()))
            .arg(format!("file://{}", page.display()))
            .output()
            .unwrap();
        assert!(st.status.success() && shot.is_file(), "screenshot {name}");
    }
}
