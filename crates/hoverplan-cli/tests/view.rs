//! `hoverplan view` opened in a real browser: headless Chromium (Debian's `chromium`, installed by
//! `.ci/run`) loads the page from disk with the network off, and the test checks the DOM the page
//! leaves, the browser's console and a screenshot.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn hoverplan(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_hoverplan")).args(args).output().expect("the binary runs")
}

/// `$HOVERPLAN_CHROMIUM`, else /usr/bin/chromium. Without one the test is skipped loudly, unless
/// `HOVERPLAN_REQUIRE_BROWSER` is set (as `.ci/run` does), where a missing browser fails it.
fn chromium() -> Option<PathBuf> {
    let path = std::env::var_os("HOVERPLAN_CHROMIUM").map(PathBuf::from).unwrap_or_else(|| "/usr/bin/chromium".into());
    if path.exists() {
        return Some(path);
    }
    assert!(
        std::env::var_os("HOVERPLAN_REQUIRE_BROWSER").is_none(),
        "HOVERPLAN_REQUIRE_BROWSER is set but there is no Chromium at {} (apt-get install chromium)",
        path.display()
    );
    eprintln!("SKIPPED: no Chromium at {} (apt-get install chromium to run the browser test)", path.display());
    None
}

/// Runs headless Chromium on `page` with `mode` (`--dump-dom` or `--screenshot=...`); returns
/// stdout and the console lines it logged.
fn browse(browser: &Path, profile: &Path, page: &Path, mode: &str) -> (String, Vec<String>) {
    let o = Command::new(browser)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--use-angle=swiftshader",
            "--enable-unsafe-swiftshader",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--enable-logging=stderr",
            "--v=0",
            "--window-size=1280,800",
            "--virtual-time-budget=8000",
            mode,
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .arg(format!("file://{}", page.display()))
        .output()
        .expect("chromium runs");
    assert!(o.status.success(), "chromium failed: {}", String::from_utf8_lossy(&o.stderr));
    let console = String::from_utf8_lossy(&o.stderr)
        .lines()
        .filter(|l| l.contains(":CONSOLE"))
        // SwiftShader's note that reading pixels back stalls the pipeline: a driver remark about
        // the page's own self-check, not a page error.
        .filter(|l| !l.contains("GL Driver Message (OpenGL, Performance"))
        .map(String::from)
        .collect();
    (String::from_utf8_lossy(&o.stdout).into_owned(), console)
}

fn attribute<'a>(dom: &'a str, name: &str) -> Option<&'a str> {
    let key = format!("{name}=\"");
    let start = dom.find(&key)? + key.len();
    Some(&dom[start..start + dom[start..].find('"')?])
}

#[test]
fn view_draws_the_scene_in_headless_chromium() {
    let Some(browser) = chromium() else { return };
    let dir = tempfile::tempdir().unwrap();
    let (plan, page) = (dir.path().join("plan.json"), dir.path().join("view.html"));
    let o = hoverplan(&["plan", "simple", "--seed", "1", "--out", plan.to_str().unwrap(), "-q"]);
    assert_eq!(o.status.code(), Some(0));
    let o = hoverplan(&["view", plan.to_str().unwrap(), "--out", page.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    let html = std::fs::read_to_string(&page).unwrap();
    assert!(!html.contains("http://") && !html.contains("https://"), "the page must not need the network");

    // The DOM dump and the screenshot are two browser runs of several seconds each: side by side.
    let shot = dir.path().join("shot.png");
    let shot_mode = format!("--screenshot={}", shot.display());
    let ((dom, console), (_, shot_console)) = std::thread::scope(|s| {
        let dump = s.spawn(|| browse(&browser, &dir.path().join("profile-dom"), &page, "--dump-dom"));
        let screenshot = browse(&browser, &dir.path().join("profile-shot"), &page, &shot_mode);
        (dump.join().expect("the DOM dump's thread"), screenshot)
    });
    assert!(console.is_empty(), "console output: {console:#?}");
    assert_eq!(attribute(&dom, "data-errors"), None, "page errors");
    assert_eq!(attribute(&dom, "data-status"), Some("drawn"), "the page's own check of its canvas");
    let drawn: usize = attribute(&dom, "data-drawn-pixels").unwrap().parse().unwrap();
    assert!(drawn > 1280 * 800 / 20, "only {drawn} pixels differ from the background");
    assert!(dom.contains("simple: success"), "the title panel names the scenario and status");

    assert!(shot_console.is_empty(), "console output: {shot_console:#?}");
    let decoder = png::Decoder::new(std::fs::File::open(&shot).unwrap());
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    let channels = info.color_type.samples();
    let pixels: Vec<&[u8]> = buf[..info.buffer_size()].chunks(channels).collect();
    // The viewport left of the 380 px control panel: the scene, not the HTML around it.
    let width = info.width as usize;
    let scene: Vec<&[u8]> = pixels.iter().enumerate().filter(|(i, _)| i % width > 380).map(|(_, p)| *p).collect();
    let background = [0xf4u8, 0xf5, 0xf7];
    let differing =
        scene.iter().filter(|p| p.iter().zip(background).map(|(a, b)| a.abs_diff(b) as u32).sum::<u32>() > 12).count();
    let colours: std::collections::HashSet<[u8; 3]> = scene.iter().map(|p| [p[0], p[1], p[2]]).collect();
    assert!(
        differing > scene.len() / 10,
        "the screenshot is nearly blank: {differing} of {} pixels drawn",
        scene.len()
    );
    assert!(colours.len() > 200, "only {} colours: not a shaded scene", colours.len());
}

/// A plan file whose scenario name, status and message are markup: the page embeds them as text
/// and JSON strings only, never as script (no browser needed).
#[test]
fn view_embeds_crafted_names_without_injecting_script() {
    let dir = tempfile::tempdir().unwrap();
    let (plan, page) = (dir.path().join("plan.json"), dir.path().join("view.html"));
    let o = hoverplan(&["plan", "simple", "--seed", "1", "--out", plan.to_str().unwrap(), "-q"]);
    assert_eq!(o.status.code(), Some(0));
    let injections = [
        "</script><script>alert(1)</script>",
        "\"-alert(1)-\"",
        "<!--<script>alert(1)//",
        "</title><script>alert(1)</script>",
        "{{DATA}}{{SCRIPT}}",
        "\u{2028}\u{2029}'&amp;",
    ];
    let mut doc: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&plan).unwrap()).unwrap();
    doc["scenario"]["name"] = injections.concat().into();
    doc["status"] = injections.iter().rev().cloned().collect::<String>().into();
    doc["message"] = injections[0].into();
    std::fs::write(&plan, doc.to_string()).unwrap();
    let o = hoverplan(&["view", plan.to_str().unwrap(), "--out", page.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    let html = std::fs::read_to_string(&page).unwrap();
    assert!(!html.contains("alert(1)</script>") && !html.contains("<script>alert"), "script injected");
    assert!(!html.contains("</title><script>") && !html.contains("<!--<script>"), "markup injected");
    // The template's own elements, and nothing else: three.js travels base64-encoded.
    assert_eq!(html.matches("<script").count(), 4, "a <script> was added");
    assert_eq!(html.matches("</script>").count(), 4, "a </script> was added");
    assert_eq!(html.matches("<title>").count(), 1);
    assert_eq!(html.matches("</title>").count(), 1);
    // The data still holds the names exactly.
    let start = html.find("<script id=\"plan-data\" type=\"application/json\">").unwrap();
    let body = &html[start..];
    let body = &body[body.find('>').unwrap() + 1..body.find("</script>").unwrap()];
    assert!(!body.contains(['<', '>', '&', '\u{2028}', '\u{2029}']), "unescaped in the JSON: {body}");
    let data: serde_json::Value = serde_json::from_str(body).unwrap();
    assert_eq!(data["name"], doc["scenario"]["name"]);
    assert_eq!(data["status"], doc["status"]);
}
