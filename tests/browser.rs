//! The viewer at `GET /`, driven in a real browser: Debian's `chromium`
//! headless through `chromedriver` (WebDriver), against `gaitplan serve` on
//! a free loopback port. The page's numbers are checked against the API's
//! own answers; any console error fails the test. Screenshots of the main
//! states are left in `target/browser-artifacts/`.
//!
//! Needs the packages `chromium` and `chromium-driver` (`.ci/run` installs
//! them); without them the test fails and says so.

use fantoccini::elements::Element;
use fantoccini::wd::WebDriverCompatibleCommand;
use fantoccini::{Client, ClientBuilder, Locator};
use serde_json::{json, Value};
use std::io::BufRead;
use std::net::TcpListener;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

const CHROMIUM: &str = "/usr/bin/chromium";
const INSTALL: &str = "scripts/test installs them (or: apt-get install -y --no-install-recommends chromium chromium-driver)";

/// A child process killed when the test ends, however it ends.
struct Reap(Child);

impl Drop for Reap {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// `gaitplan serve` on ephemeral ports; its HTTP address from the first
/// (JSON) log line.
fn serve(extra: &[&str]) -> (Reap, String) {
    let mut child = Reap(
        Command::new(env!("CARGO_BIN_EXE_gaitplan"))
            .args([
                "serve",
                "--http",
                "127.0.0.1:0",
                "--grpc",
                "127.0.0.1:0",
                "--json-logs",
            ])
            .args(extra)
            .env_remove("GAITPLAN_HTTP")
            .env_remove("GAITPLAN_GRPC")
            .env_remove("GAITPLAN_AUTH_TOKENS")
            .env_remove("GAITPLAN_AUTH_TOKENS_FILE")
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .expect("the binary starts"),
    );
    let stderr = child.0.stderr.take().unwrap();
    let mut lines = std::io::BufReader::new(stderr).lines();
    let first = lines.next().expect("a first log line").unwrap();
    // Keep draining the logs so that the server never blocks on them.
    std::thread::spawn(move || lines.map_while(Result::ok).for_each(drop));
    let v: Value = serde_json::from_str(&first).expect("the log line is JSON");
    assert_eq!(v["fields"]["message"], "gaitplan listening", "{v}");
    let http = v["fields"]["http"].as_str().unwrap().to_string();
    (child, format!("http://{http}"))
}

fn free_port() -> u16 {
    TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// chromedriver on a free port, once it accepts connections.
fn chromedriver() -> (Reap, String) {
    assert!(
        Path::new(CHROMIUM).exists(),
        "the browser test needs Debian's chromium at {CHROMIUM}: {INSTALL}"
    );
    let port = free_port();
    let child = Command::new("chromedriver")
        .arg(format!("--port={port}"))
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap_or_else(|e| panic!("the browser test needs chromedriver ({e}): {INSTALL}"));
    let mut child = Reap(child);
    // Until it listens, or it exits: an event either way, however slow.
    while std::net::TcpStream::connect(("127.0.0.1", port)).is_err() {
        if let Some(status) = child.0.try_wait().unwrap() {
            panic!("chromedriver exited ({status}) before it listened: {INSTALL}");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    (child, format!("http://127.0.0.1:{port}"))
}

/// chromedriver's `se/log`: the browser's console entries since the last call.
#[derive(Debug)]
struct BrowserLog;

impl WebDriverCompatibleCommand for BrowserLog {
    fn endpoint(
        &self,
        base_url: &url::Url,
        session_id: Option<&str>,
    ) -> Result<url::Url, url::ParseError> {
        base_url.join(&format!("session/{}/se/log", session_id.unwrap_or("")))
    }

    fn method_and_body(&self, _: &url::Url) -> (http::Method, Option<String>) {
        (http::Method::POST, Some(r#"{"type": "browser"}"#.into()))
    }
}

/// The console's warnings and errors since the last call: chromedriver's
/// log (load-time errors and failed requests included) and what the page's
/// `console.error` wrapper and `error` listeners caught.
async fn console_errors(c: &Client) -> Vec<String> {
    let log = c
        .issue_cmd(BrowserLog)
        .await
        .expect("chromedriver's browser log");
    let mut out: Vec<String> = log
        .as_array()
        .expect("log entries")
        .iter()
        .filter(|e| e["level"] == "SEVERE" || e["level"] == "WARNING")
        .map(|e| format!("{} {}", e["level"], e["message"]))
        .collect();
    let caught = c
        .execute(
            "const e = window.__caught || []; window.__caught = []; return e;",
            vec![],
        )
        .await
        .unwrap();
    out.extend(
        caught
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_str().unwrap_or("?").to_string()),
    );
    out
}

/// Collects `console.error` calls and uncaught errors into `window.__caught`.
const CATCH: &str = "window.__caught = [];
    const error = console.error.bind(console);
    console.error = (...a) => { window.__caught.push('console.error: ' + a.join(' ')); error(...a); };
    window.addEventListener('error', (e) => window.__caught.push('error: ' + e.message));
    window.addEventListener('unhandledrejection', (e) => window.__caught.push('rejection: ' + e.reason));";

async fn open(c: &Client, url: &str) {
    c.goto(url).await.unwrap();
    c.execute(CATCH, vec![]).await.unwrap();
}

fn artifacts() -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .parent()
        .unwrap()
        .join("browser-artifacts");
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Sizes the window so that the page itself gets `w` × `h` CSS pixels.
async fn viewport(c: &Client, w: u32, h: u32) {
    c.set_window_size(w, h).await.unwrap();
    let chrome = c
        .execute(
            "return [window.outerWidth - window.innerWidth, window.outerHeight - window.innerHeight];",
            vec![],
        )
        .await
        .unwrap();
    let extra = |n: usize| chrome[n].as_u64().unwrap() as u32;
    c.set_window_size(w + extra(0), h + extra(1)).await.unwrap();
}

/// The whole page at the window's width, then the window as it was.
async fn full_screenshot(c: &Client, name: &str) {
    let (w, h) = c.get_window_size().await.unwrap();
    let height = c
        .execute("return document.documentElement.scrollHeight;", vec![])
        .await
        .unwrap()
        .as_u64()
        .unwrap();
    c.execute("window.scrollTo(0, 0);", vec![]).await.unwrap();
    c.set_window_size(w as u32, height as u32 + 100)
        .await
        .unwrap();
    screenshot(c, name).await;
    c.set_window_size(w as u32, h as u32).await.unwrap();
}

async fn screenshot(c: &Client, name: &str) {
    let png = c.screenshot().await.unwrap();
    std::fs::write(artifacts().join(format!("{name}.png")), png).unwrap();
}

/// The rendered text of the element `id` ("" when there is none), read in
/// one script call: the page re-renders its summary after every answer, so
/// a found element can go stale before a separate read of its text (a
/// StaleElementReference seen once on a loaded CI machine).
async fn text(c: &Client, id: &str) -> String {
    c.execute(
        "const e = document.getElementById(arguments[0]); return e ? e.innerText : '';",
        vec![serde_json::to_value(id).unwrap()],
    )
    .await
    .unwrap()
    .as_str()
    .unwrap_or_default()
    .trim()
    .to_string()
}

/// Picks the export format `format` and asks for the export.
async fn export_as(c: &Client, format: &str) {
    c.find(Locator::Id("export-format"))
        .await
        .unwrap()
        .select_by_value(format)
        .await
        .unwrap();
    c.find(Locator::Id("run-export"))
        .await
        .unwrap()
        .click()
        .await
        .unwrap();
}

/// Waits until the element `id` shows a non-empty text, and returns it.
async fn wait_text(c: &Client, id: &str) -> String {
    wait_text_until(c, id, "stays empty", |t| !t.is_empty()).await
}

/// Waits until the text of the element `id` is `done`, and returns it: the
/// page's own event, polled with no deadline (a slow machine only waits
/// longer); every 200 polls it says what it still waits for (`what`), so a
/// page that never gets there shows in the log.
async fn wait_text_until(c: &Client, id: &str, what: &str, done: impl Fn(&str) -> bool) -> String {
    for polls in 1usize.. {
        let t = text(c, id).await;
        if done(&t) {
            return t;
        }
        if polls % 200 == 0 {
            eprintln!("still waiting: #{id} {what} (shows {t:?})");
        }
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    unreachable!("the polls never end")
}

async fn field(c: &Client, path: &str) -> Element {
    let id = format!("f-{}", path.replace('.', "-"));
    c.find(Locator::Id(&id)).await.unwrap()
}

async fn post(base: &str, op: &str, body: &Value, token: Option<&str>) -> (u16, Value) {
    let mut req = reqwest::Client::new()
        .post(format!("{base}/v1/{op}"))
        .header("content-type", "application/json")
        .body(body.to_string());
    if let Some(t) = token {
        req = req.bearer_auth(t);
    }
    let r = req.send().await.unwrap();
    let status = r.status().as_u16();
    (
        status,
        serde_json::from_slice(&r.bytes().await.unwrap()).unwrap(),
    )
}

/// Moves the viewer's time slider to sample `k`, as dragging it does.
async fn scrub_to(c: &Client, k: usize) {
    c.execute(
        "const s = document.getElementById('scrub'); s.value = arguments[0]; s.dispatchEvent(new Event('input', {bubbles: true}));",
        vec![json!(k)],
    )
    .await
    .unwrap();
}

/// Each readout `(id, series key, decimals)` shows the series' value at
/// sample `k`.
async fn assert_readouts(c: &Client, series: &Value, k: usize, readouts: &[(&str, &str, i32)]) {
    for &(id, key, decimals) in readouts {
        assert_shown(
            &text(c, id).await,
            series[key][k].as_f64().unwrap(),
            decimals,
            key,
        );
    }
}

/// Types `typed` into the field at `path` and plans: the page shows the
/// server's 422 message for `bad` (the same request sent directly) beside
/// that field, marks it invalid, and logs the refused request and nothing
/// else. Returns the field.
async fn refused_beside_its_input(
    c: &Client,
    base: &str,
    path: &str,
    typed: &str,
    bad: &Value,
    shot: &str,
) -> Element {
    let input = field(c, path).await;
    input.clear().await.unwrap();
    input.send_keys(typed).await.unwrap();
    c.find(Locator::Id("run-plan"))
        .await
        .unwrap()
        .click()
        .await
        .unwrap();
    let shown = wait_text(c, &format!("err-f-{}", path.replace('.', "-"))).await;
    let (status, error) = post(base, "plan", bad, None).await;
    assert_eq!(status, 422, "{error}");
    assert_eq!(error["error"]["field"], path);
    assert_eq!(shown, error["error"]["message"].as_str().unwrap());
    assert_eq!(
        input.attr("aria-invalid").await.unwrap().as_deref(),
        Some("true")
    );
    screenshot(c, shot).await;
    let errors = console_errors(c).await;
    assert!(
        errors.len() == 1 && errors[0].contains("/v1/plan") && errors[0].contains("422"),
        "{errors:?}"
    );
    input
}

fn number(s: &str) -> f64 {
    s.trim()
        .parse()
        .unwrap_or_else(|_| panic!("{s:?} is a number"))
}

/// `shown` is `want` rounded to `decimals` places.
fn assert_shown(shown: &str, want: f64, decimals: i32, what: &str) {
    let half = 0.5 * 10f64.powi(-decimals) * (1.0 + 1e-9);
    let got = number(shown);
    assert!(
        (got - want).abs() <= half,
        "{what}: the page shows {shown}, the API says {want}"
    );
}

/// Sessions started by this process: each gets its own profile, since the
/// tests run side by side and Chromium locks a profile to one browser.
static SESSIONS: AtomicUsize = AtomicUsize::new(0);

/// The 3-D margin `shown` and the sagittal and lateral minima the page
/// shows are the API's `margin`'s (mm, three decimals).
async fn assert_3d_margins_shown(c: &Client, shown: &str, m: &Value) {
    assert_shown(
        shown,
        m["min"].as_f64().unwrap() * 1e3,
        3,
        "3-D margin [mm]",
    );
    for (id, key) in [
        ("sagittal-min", "sagittal_min"),
        ("lateral-min", "lateral_min"),
    ] {
        assert_shown(&text(c, id).await, m[key].as_f64().unwrap() * 1e3, 3, key);
    }
}

async fn session(driver: &str) -> Client {
    let profile = std::env::temp_dir().join(format!(
        "gaitplan-chromium-{}-{}",
        std::process::id(),
        SESSIONS.fetch_add(1, Ordering::Relaxed)
    ));
    let caps = json!({
        "browserName": "chrome",
        "goog:chromeOptions": {
            "binary": CHROMIUM,
            "args": [
                "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
                "--no-first-run", "--disable-background-networking",
                "--disable-component-update", "--disable-sync",
                "--disable-dev-shm-usage", "--hide-scrollbars",
                format!("--user-data-dir={}", profile.display()),
            ],
        },
        "goog:loggingPrefs": {"browser": "ALL"},
    });
    let Value::Object(caps) = caps else {
        unreachable!()
    };
    let connector = hyper_util::client::legacy::connect::HttpConnector::new();
    ClientBuilder::new(connector)
        .capabilities(caps)
        .connect(driver)
        .await
        .unwrap_or_else(|e| panic!("chromium starts under chromedriver ({e}): {INSTALL}"))
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_viewer_plans_draws_and_reports_errors_in_chromium() {
    let started = Instant::now();
    let (_server, base) = serve(&[]);
    let (_driver, driver) = chromedriver();
    let c = session(&driver).await;
    viewport(&c, 1280, 800).await;

    // The page, the preset, a plan.
    open(&c, &format!("{base}/")).await;
    assert_eq!(c.title().await.unwrap(), "gaitplan viewer");
    field(&c, "preset")
        .await
        .select_by_value("paper-fig8")
        .await
        .unwrap();
    c.find(Locator::Id("run-plan"))
        .await
        .unwrap()
        .click()
        .await
        .unwrap();
    let shown = wait_text(&c, "margin-min").await;
    let request =
        json!({"preset": "paper-fig8", "search": {"map": true}, "output": {"series": true}});
    let (status, plan) = post(&base, "plan", &request, None).await;
    assert_eq!(status, 200, "{plan}");
    let margin = plan["margin"]["min"].as_f64().unwrap();
    assert_shown(&shown, margin * 1e3, 3, "margin [mm]");
    // The plan exported as CSV: the files the API's export gives, offered
    // as downloads.
    export_as(&c, "csv").await;
    let listed = wait_text(&c, "export-files").await;
    let exported = reqwest::Client::new()
        .post(format!("{base}/v1/export?format=csv&op=plan"))
        .header("content-type", "application/json")
        .body(request.to_string())
        .send()
        .await
        .unwrap();
    assert_eq!(exported.status().as_u16(), 200);
    let exported: Value = serde_json::from_slice(&exported.bytes().await.unwrap()).unwrap();
    let names: Vec<&str> = exported["files"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["name"].as_str().unwrap())
        .collect();
    assert!(!names.is_empty(), "{exported}");
    assert_eq!(listed.split_whitespace().collect::<Vec<_>>(), names);
    // The ROS 2 recording comes as base64: the link offers its bytes.
    c.execute(
        "window.exportedBlobs = [];
         const make = URL.createObjectURL;
         URL.createObjectURL = (b) => { window.exportedBlobs.push(b); return make(b); };",
        vec![],
    )
    .await
    .unwrap();
    export_as(&c, "mcap").await;
    wait_text_until(&c, "export-files", "has no gaitplan.mcap link", |t| {
        t == "gaitplan.mcap"
    })
    .await;
    // The page's policy keeps scripts from loading blob: links, so the
    // blob is read where the viewer makes it.
    let got = c
        .execute_async(
            "const done = arguments[arguments.length - 1];
             window.exportedBlobs.at(-1).arrayBuffer()
               .then((b) => done(Array.from(new Uint8Array(b))));",
            vec![],
        )
        .await
        .unwrap();
    let got: Vec<u8> = serde_json::from_value(got).unwrap();
    let want = gaitplan::export::export_json(
        gaitplan::export::Op::Plan,
        gaitplan::export::Format::Mcap,
        request.to_string().as_bytes(),
    )
    .unwrap();
    assert!(
        got == want.files[0].bytes(),
        "the download is the recording's bytes"
    );
    let best = text(&c, "best").await;
    let (x_sd, x_ed) = best.split_once(',').unwrap();
    assert_shown(x_sd, plan["hip"]["x_sd"].as_f64().unwrap(), 4, "x_sd");
    assert_shown(x_ed, plan["hip"]["x_ed"].as_f64().unwrap(), 4, "x_ed");
    assert!(
        c.find(Locator::Id("map-panel"))
            .await
            .unwrap()
            .is_displayed()
            .await
            .unwrap(),
        "the margin map is shown"
    );
    screenshot(&c, "plan").await;
    full_screenshot(&c, "plan-full").await;
    assert_eq!(console_errors(&c).await, Vec::<String>::new());

    // Scrub the timeline: the shown time and ZMP are the series' at that sample.
    let series = &plan["series"];
    let n = series["t"].as_array().unwrap().len();
    let k = n * 2 / 3;
    let scrub = c.find(Locator::Id("scrub")).await.unwrap();
    scrub_to(&c, k).await;
    assert_readouts(&c, series, k, &[("time", "t", 3), ("zmp", "zmp_x", 4)]).await;
    screenshot(&c, "scrubbed").await;
    full_screenshot(&c, "scrubbed-full").await;
    // The keyboard moves it too: one sample per arrow key.
    scrub.send_keys("\u{E014}").await.unwrap(); // ArrowRight
    assert_shown(
        &text(&c, "time").await,
        series["t"][k + 1].as_f64().unwrap(),
        3,
        "t after →",
    );
    // Play runs the clock; pause stops it.
    let play = c.find(Locator::Id("play")).await.unwrap();
    play.click().await.unwrap();
    let before = series["t"][k + 1].as_f64().unwrap();
    wait_text_until(&c, "time", "stays put while playing", |t| {
        number(t) != before
    })
    .await;
    play.click().await.unwrap();
    let paused = text(&c, "time").await;
    // However slow the page, a paused clock cannot move.
    tokio::time::sleep(Duration::from_millis(200)).await;
    assert_eq!(text(&c, "time").await, paused, "paused stays put");

    // Evaluate: the plan's best point, filled in by the plan, gives its margin.
    c.find(Locator::Id("run-evaluate"))
        .await
        .unwrap()
        .click()
        .await
        .unwrap();
    wait_text_until(&c, "call", "shows no evaluate answer", |t| t == "evaluate").await;
    assert_shown(
        &text(&c, "margin-min").await,
        margin * 1e3,
        3,
        "evaluated margin [mm]",
    );

    // An invalid value: the server's 422 message next to the field it names.
    let mut bad = request.clone();
    bad["gait"] = json!({"step_period": -0.9});
    let period =
        refused_beside_its_input(&c, &base, "gait.step_period", "-0.9", &bad, "error").await;
    // A value that is no number never leaves the page.
    period.clear().await.unwrap();
    period.send_keys("fast").await.unwrap();
    c.find(Locator::Id("run-evaluate"))
        .await
        .unwrap()
        .click()
        .await
        .unwrap();
    assert_eq!(
        wait_text(&c, "err-f-gait-step_period").await,
        "not a number"
    );
    period.clear().await.unwrap();

    // Optimise with knots: the iterations are listed.
    let knots = field(&c, "knots_per_phase").await;
    c.execute(
        "arguments[0].closest('details').open = true;",
        vec![serde_json::to_value(&knots).unwrap()],
    )
    .await
    .unwrap();
    knots.send_keys("2").await.unwrap();
    c.find(Locator::Id("run-optimise"))
        .await
        .unwrap()
        .click()
        .await
        .unwrap();
    while c
        .find_all(Locator::Css("#iterations tbody tr"))
        .await
        .unwrap()
        .is_empty()
    {
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    let (status, optimised) = post(
        &base,
        "optimise",
        &json!({"preset": "paper-fig8", "knots_per_phase": 2, "output": {"series": true}}),
        None,
    )
    .await;
    assert_eq!(status, 200, "{optimised}");
    assert_shown(
        &text(&c, "margin-min").await,
        optimised["margin"]["min"].as_f64().unwrap() * 1e3,
        3,
        "optimised margin [mm]",
    );
    let rows = c
        .find_all(Locator::Css("#iterations tbody tr"))
        .await
        .unwrap();
    assert_eq!(
        rows.len(),
        optimised["iterations"].as_array().unwrap().len() + 1
    );
    screenshot(&c, "optimise").await;
    full_screenshot(&c, "optimise-full").await;

    // The address is the state: opening it again runs the same call.
    let link = c.current_url().await.unwrap().to_string();
    assert!(
        link.contains("op=optimise") && link.contains("knots_per_phase=2"),
        "{link}"
    );
    open(&c, "about:blank").await;
    open(&c, &link).await;
    assert_shown(
        &wait_text(&c, "margin-min").await,
        optimised["margin"]["min"].as_f64().unwrap() * 1e3,
        3,
        "margin from the link [mm]",
    );

    // A whole walk: its margin, and its series on the timeline.
    field(&c, "steps").await.send_keys("2").await.unwrap();
    c.find(Locator::Id("run-plan"))
        .await
        .unwrap()
        .click()
        .await
        .unwrap();
    let shown = wait_text(&c, "walk-min").await;
    let mut walk = request.clone();
    walk["steps"] = json!(2);
    let (status, walked) = post(&base, "plan", &walk, None).await;
    assert_eq!(status, 200, "{walked}");
    let whole = &walked["walk"]["margin"]["whole"]["min"];
    assert_shown(
        &shown,
        whole.as_f64().unwrap() * 1e3,
        3,
        "whole walk margin [mm]",
    );
    c.find(Locator::Id("view"))
        .await
        .unwrap()
        .select_by_value("walk")
        .await
        .unwrap();
    let t = walked["walk"]["series"]["t"].as_array().unwrap();
    let max: usize = c
        .find(Locator::Id("scrub"))
        .await
        .unwrap()
        .attr("max")
        .await
        .unwrap()
        .unwrap()
        .parse()
        .unwrap();
    assert_eq!(max + 1, t.len(), "the timeline is the walk's");
    screenshot(&c, "walk").await;
    field(&c, "steps").await.clear().await.unwrap();

    // A narrow screen: one column, nothing wider than the window.
    viewport(&c, 420, 900).await;
    let wide: bool = c
        .execute(
            "return document.documentElement.scrollWidth > window.innerWidth;",
            vec![],
        )
        .await
        .unwrap()
        .as_bool()
        .unwrap();
    assert!(!wide, "the page scrolls sideways on a narrow screen");
    screenshot(&c, "narrow").await;
    c.execute(
        "document.getElementById('results').scrollIntoView();",
        vec![],
    )
    .await
    .unwrap();
    screenshot(&c, "narrow-results").await;
    assert_eq!(console_errors(&c).await, Vec::<String>::new());
    viewport(&c, 1280, 800).await;

    // With auth on, the token field is the bearer token.
    let (_secured, secured) = serve(&["--auth-tokens", "viewer-secret"]);
    open(&c, &format!("{secured}/#preset=paper-fig8")).await;
    c.find(Locator::Id("run-plan"))
        .await
        .unwrap()
        .click()
        .await
        .unwrap();
    let refused = wait_text(&c, "err-f-token").await;
    let (status, error) = post(&secured, "plan", &request, None).await;
    assert_eq!(status, 401);
    assert_eq!(refused, error["error"]["message"].as_str().unwrap());
    let errors = console_errors(&c).await;
    assert!(errors.len() == 1 && errors[0].contains("401"), "{errors:?}");
    field(&c, "token")
        .await
        .send_keys("viewer-secret")
        .await
        .unwrap();
    c.find(Locator::Id("run-plan"))
        .await
        .unwrap()
        .click()
        .await
        .unwrap();
    while !text(&c, "err-f-token").await.is_empty()
        || c.find(Locator::Id("margin-min")).await.is_err()
    {
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    assert_shown(
        &text(&c, "margin-min").await,
        margin * 1e3,
        3,
        "margin with auth [mm]",
    );
    assert!(!c
        .current_url()
        .await
        .unwrap()
        .as_str()
        .contains("viewer-secret"));
    assert_eq!(console_errors(&c).await, Vec::<String>::new());

    c.close().await.unwrap();
    eprintln!(
        "browser test: {:.1} s, screenshots in {}",
        started.elapsed().as_secs_f64(),
        artifacts().display()
    );
}

/// Runs `script` in the page and returns what it returns.
/// Whether the canvas `id` drew something: some pixel is not blank.
async fn inked(c: &Client, id: &str) -> bool {
    js(
        c,
        &format!(
            "const c = document.getElementById('{id}'); \
             const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data; \
             return d.some((v, n) => n % 4 === 3 && v > 0);"
        ),
    )
    .await
        == json!(true)
}

async fn js(c: &Client, script: &str) -> Value {
    c.execute(script, vec![]).await.unwrap()
}

/// The lateral plane in the viewer: the toggle and widths in the form, a
/// 3-D plan's margins as the API gives them, its top view and frontal plane
/// following the timeline, the evaluate of its four knots, a 3-D walk, and a
/// refused lateral field shown beside its input.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_viewer_draws_a_3d_plan_and_walk_in_chromium() {
    let (_server, base) = serve(&[]);
    let (_driver, driver) = chromedriver();
    let c = session(&driver).await;
    viewport(&c, 1280, 1000).await;
    open(&c, &format!("{base}/")).await;
    assert!(
        !c.find(Locator::Id("lateral-views"))
            .await
            .unwrap()
            .is_displayed()
            .await
            .unwrap(),
        "no 3-D views before a 3-D answer"
    );
    field(&c, "preset")
        .await
        .select_by_value("paper-fig8")
        .await
        .unwrap();
    js(
        &c,
        "document.getElementById('f-lateral').closest('details').open = true; return null;",
    )
    .await;
    let width = field(&c, "lateral.step_width").await;
    assert!(
        !width.is_displayed().await.unwrap(),
        "widths hidden while off"
    );
    field(&c, "lateral").await.click().await.unwrap();
    width.send_keys("0.22").await.unwrap();
    c.find(Locator::Id("run-plan"))
        .await
        .unwrap()
        .click()
        .await
        .unwrap();
    let shown = wait_text(&c, "margin-min").await;
    let request = json!({"preset": "paper-fig8", "lateral": {"step_width": 0.22},
                         "search": {"map": true}, "output": {"series": true}});
    let (status, plan) = post(&base, "plan", &request, None).await;
    assert_eq!(status, 200, "{plan}");
    assert_3d_margins_shown(&c, &shown, &plan["margin"]).await;
    let best = text(&c, "best-y").await;
    let (y_s, y_e) = best.split_once(',').unwrap();
    assert_shown(y_s, plan["hip"]["y_s"].as_f64().unwrap(), 4, "y_s");
    assert_shown(y_e, plan["hip"]["y_e"].as_f64().unwrap(), 4, "y_e");
    assert!(
        c.find(Locator::Id("lateral-views"))
            .await
            .unwrap()
            .is_displayed()
            .await
            .unwrap(),
        "the top view and the frontal plane are shown"
    );

    // Scrubbed: the readouts are the series' lateral ZMP, polygon and sway.
    let series = &plan["series"];
    let k = series["t"].as_array().unwrap().len() / 3;
    scrub_to(&c, k).await;
    assert_readouts(
        &c,
        series,
        k,
        &[("zmp-y", "zmp_y", 4), ("hip-y", "hip_y", 4)],
    )
    .await;
    let ys: Vec<f64> = series["region"][k]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v[1].as_f64().unwrap())
        .collect();
    let extent = text(&c, "polygon-y").await;
    let (lo, hi) = extent.split_once(',').unwrap();
    assert_shown(
        lo,
        ys.iter().copied().fold(f64::INFINITY, f64::min),
        3,
        "polygon y min",
    );
    assert_shown(
        hi,
        ys.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        3,
        "polygon y max",
    );
    assert_shown(
        &text(&c, "margin-now").await,
        series["margin"][k].as_f64().unwrap() * 1e3,
        2,
        "3-D margin now [mm]",
    );
    // Both canvases drew something.
    for id in ["top", "frontal-plot"] {
        assert!(inked(&c, id).await, "#{id} is drawn");
    }
    js(
        &c,
        "document.getElementById('walk-panel').scrollIntoView(); return null;",
    )
    .await;
    screenshot(&c, "plan-3d").await;
    full_screenshot(&c, "plan-3d-full").await;
    assert_eq!(console_errors(&c).await, Vec::<String>::new());

    // Evaluate at the plan's four knots, filled in by the plan: its margin.
    c.find(Locator::Id("run-evaluate"))
        .await
        .unwrap()
        .click()
        .await
        .unwrap();
    wait_text_until(&c, "call", "shows no evaluate answer", |t| t == "evaluate").await;
    assert_shown(
        &text(&c, "margin-min").await,
        plan["margin"]["min"].as_f64().unwrap() * 1e3,
        3,
        "evaluated 3-D margin [mm]",
    );

    // A 3-D walk of two steps, from the page's address.
    let link = c.current_url().await.unwrap().to_string();
    assert!(
        link.contains("lateral=1") && link.contains("lateral.step_width=0.22"),
        "{link}"
    );
    let walk_link = link.replace("op=evaluate", "op=plan") + "&steps=2&view=walk";
    open(&c, "about:blank").await;
    open(&c, &walk_link).await;
    let shown = wait_text(&c, "walk-min").await;
    let mut walk = request.clone();
    walk["steps"] = json!(2);
    let (status, walked) = post(&base, "plan", &walk, None).await;
    assert_eq!(status, 200, "{walked}");
    let whole = walked["walk"]["margin"]["whole"]["min"].as_f64().unwrap();
    assert_shown(&shown, whole * 1e3, 3, "3-D walk margin [mm]");
    let n = walked["walk"]["series"]["t"].as_array().unwrap().len();
    let k = n / 2;
    scrub_to(&c, k).await;
    assert_readouts(&c, &walked["walk"]["series"], k, &[("zmp-y", "zmp_y", 4)]).await;
    js(
        &c,
        "document.getElementById('walk-panel').scrollIntoView(); return null;",
    )
    .await;
    screenshot(&c, "walk-3d").await;
    assert_eq!(console_errors(&c).await, Vec::<String>::new());

    // A refused lateral field: the server's message beside its input.
    js(
        &c,
        "document.getElementById('f-lateral').closest('details').open = true; return null;",
    )
    .await;
    let mut bad = walk.clone();
    bad["lateral"]["step_width"] = json!(0.05);
    refused_beside_its_input(&c, &base, "lateral.step_width", "0.05", &bad, "error-3d").await;
    c.close().await.unwrap();
}

/// A footstep walk in the viewer (docs/api.md "Footstep walks"): the
/// footsteps field from the page's address, the whole walk's margin as the
/// API gives it, the turned soles from above following the timeline, and a
/// refused footstep shown beside the field.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_viewer_draws_a_footstep_walk_in_chromium() {
    let (_server, base) = serve(&[]);
    let (_driver, driver) = chromedriver();
    let c = session(&driver).await;
    viewport(&c, 1280, 1000).await;
    let steps = json!([
        {"side": "left", "x": 0.0, "y": 0.1},
        {"side": "right", "x": 0.0, "y": -0.1},
        {"side": "left", "x": 0.3, "y": 0.12, "yaw": 0.15},
        {"side": "right", "x": 0.55, "y": -0.05, "yaw": 0.3, "gait": {"step_period": 0.8}},
        {"side": "left", "x": 0.7, "y": 0.2, "yaw": 0.3},
        {"side": "right", "x": 0.75, "y": 0.02, "yaw": 0.3}
    ]);
    let encoded: String =
        url::form_urlencoded::byte_serialize(steps.to_string().as_bytes()).collect();
    open(
        &c,
        &format!(
            "{base}/#preset=paper-fig8&lateral=1&hip.x_sd=0.17&hip.x_ed=0.325&footsteps={encoded}\
             &op=evaluate&view=walk"
        ),
    )
    .await;
    let shown = wait_text(&c, "walk-min").await;
    let request = json!({"preset": "paper-fig8", "lateral": {}, "footsteps": steps,
                         "hip": {"x_sd": 0.17, "x_ed": 0.325}, "output": {"series": true}});
    let (status, walked) = post(&base, "evaluate", &request, None).await;
    assert_eq!(status, 200, "{walked}");
    let walk = &walked["walk"];
    let whole = walk["margin"]["whole"]["min"].as_f64().unwrap();
    assert_shown(&shown, whole * 1e3, 3, "footstep walk margin [mm]");
    let series = &walk["series"];
    let k = series["t"].as_array().unwrap().len() / 2;
    scrub_to(&c, k).await;
    assert_readouts(
        &c,
        series,
        k,
        &[("zmp-y", "zmp_y", 4), ("hip-y", "hip_y", 4)],
    )
    .await;
    assert!(inked(&c, "top").await, "#top is drawn");
    js(
        &c,
        "document.getElementById('walk-panel').scrollIntoView(); return null;",
    )
    .await;
    screenshot(&c, "walk-footsteps").await;
    assert_eq!(console_errors(&c).await, Vec::<String>::new());

    // Two left feet in a row: the server's message beside the field.
    let mut bad = steps.clone();
    bad[3]["side"] = json!("left");
    js(
        &c,
        "document.getElementById('f-footsteps').closest('details').open = true; return null;",
    )
    .await;
    let input = field(&c, "footsteps").await;
    input.clear().await.unwrap();
    input.send_keys(&bad.to_string()).await.unwrap();
    c.find(Locator::Id("run-evaluate"))
        .await
        .unwrap()
        .click()
        .await
        .unwrap();
    let shown = wait_text(&c, "err-f-footsteps").await;
    let mut refused = request.clone();
    refused["footsteps"] = bad;
    let (status, error) = post(&base, "evaluate", &refused, None).await;
    assert_eq!(status, 422, "{error}");
    assert_eq!(error["error"]["field"], "footsteps[3].side");
    assert_eq!(shown, error["error"]["message"].as_str().unwrap());
    assert_eq!(
        input.attr("aria-invalid").await.unwrap().as_deref(),
        Some("true")
    );
    c.close().await.unwrap();
}

/// The lateral plane on a slope (docs/model.md §11, *On slopes and
/// stairs*): a 3-D plan up a 0.1 rad slope from the page's address, its
/// 3-D margins as the API's, the top view drawn in the slope's plane.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_viewer_draws_a_3d_plan_on_a_slope_in_chromium() {
    let (_server, base) = serve(&[]);
    let (_driver, driver) = chromedriver();
    let c = session(&driver).await;
    viewport(&c, 1280, 1000).await;
    open(
        &c,
        &format!(
            "{base}/#preset=paper-fig7&lateral=1&terrain.kind=slope&terrain.angle=0.1&op=plan"
        ),
    )
    .await;
    let shown = wait_text(&c, "margin-min").await;
    let request = json!({"preset": "paper-fig7", "lateral": {},
                         "terrain": {"kind": "slope", "angle": 0.1},
                         "search": {"map": true}, "output": {"series": true}});
    let (status, plan) = post(&base, "plan", &request, None).await;
    assert_eq!(status, 200, "{plan}");
    assert_3d_margins_shown(&c, &shown, &plan["margin"]).await;
    let series = &plan["series"];
    let k = series["t"].as_array().unwrap().len() / 2;
    scrub_to(&c, k).await;
    assert_readouts(
        &c,
        series,
        k,
        &[("zmp-y", "zmp_y", 4), ("hip-y", "hip_y", 4)],
    )
    .await;
    assert!(inked(&c, "top").await, "#top is drawn");
    assert_eq!(console_errors(&c).await, Vec::<String>::new());
    c.close().await.unwrap();
}
