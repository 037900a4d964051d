//! Headless Chromium for the viewer tests: finding it (CI must have it: `.ci/run` installs it,
//! and without it a test fails under `CI` instead of passing unseen), screenshots, console
//! errors, a PNG decoder for what it writes, and a body to look at.
#![allow(dead_code)]

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

/// The Chromium binary: `$SKELFIX_CHROMIUM`, else `/usr/bin/chromium`. `None` (the caller
/// skips, saying so) only outside CI; under `CI` a missing browser fails the test.
pub fn chromium() -> Option<PathBuf> {
    let path = std::env::var_os("SKELFIX_CHROMIUM")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("/usr/bin/chromium"));
    if path.exists() {
        return Some(path);
    }
    if std::env::var_os("CI").is_some() {
        panic!(
            "{} is missing: CI renders the viewer in Chromium (.ci/run installs it with apt-get install -y chromium)",
            path.display()
        );
    }
    eprintln!(
        "SKIPPED: no Chromium at {} (set SKELFIX_CHROMIUM, or apt-get install -y chromium)",
        path.display()
    );
    None
}

/// The flags that keep a headless run local and quiet (no network of its own, no profile).
pub fn headless(chromium: &Path, profile: &Path) -> Command {
    let mut c = Command::new(chromium);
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
        "--force-device-scale-factor=1",
    ])
    .arg(format!("--user-data-dir={}", profile.display()));
    c
}

/// Renders `url` at `width` x `height` into `png`; returns the console lines Chromium logged
/// (`--enable-logging=stderr` prints each console message and uncaught exception as a
/// `...:CONSOLE...` line).
pub fn screenshot(
    chromium: &Path,
    dir: &Path,
    url: &str,
    png: &Path,
    size: (u32, u32),
) -> Vec<String> {
    let profile = dir.join(format!(
        "profile-{}",
        png.file_stem().unwrap().to_string_lossy()
    ));
    let mut cmd = headless(chromium, &profile);
    cmd.args(["--enable-logging=stderr", "--v=0"])
        .arg(format!("--screenshot={}", png.display()))
        .arg(format!("--window-size={},{}", size.0, size.1))
        .arg(url);
    let out = run_bounded(cmd, Duration::from_secs(120));
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(png.exists(), "no screenshot of {url}:\n{err}");
    err.lines()
        .filter(|l| l.contains(":CONSOLE"))
        .map(str::to_string)
        .collect()
}

/// Runs `cmd`, killing it after `limit`.
pub fn run_bounded(mut cmd: Command, limit: Duration) -> std::process::Output {
    use std::process::Stdio;
    let mut child = cmd
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("starting chromium");
    let (mut so, mut se) = (child.stdout.take().unwrap(), child.stderr.take().unwrap());
    let t_out = std::thread::spawn(move || {
        let mut v = Vec::new();
        let _ = so.read_to_end(&mut v);
        v
    });
    let t_err = std::thread::spawn(move || {
        let mut v = Vec::new();
        let _ = se.read_to_end(&mut v);
        v
    });
    let start = std::time::Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            break child.wait().unwrap();
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    std::process::Output {
        status,
        stdout: t_out.join().unwrap(),
        stderr: t_err.join().unwrap(),
    }
}

/// An 8-bit RGB or RGBA PNG, decoded to RGB rows.
pub struct Image {
    pub width: usize,
    pub height: usize,
    pub rgb: Vec<[u8; 3]>,
}

/// Decodes the PNGs Chromium writes: 8-bit truecolour (with or without alpha), not
/// interlaced, the five row filters of the PNG specification.
pub fn decode_png(b: &[u8]) -> Image {
    assert_eq!(&b[..8], b"\x89PNG\r\n\x1a\n", "PNG signature");
    let be = |at: usize| u32::from_be_bytes(b[at..at + 4].try_into().unwrap()) as usize;
    let (mut at, mut idat) = (8, Vec::new());
    let (mut width, mut height, mut channels) = (0, 0, 0);
    while at + 12 <= b.len() {
        let len = be(at);
        let kind = &b[at + 4..at + 8];
        let data = &b[at + 8..at + 8 + len];
        match kind {
            b"IHDR" => {
                width = be(at + 8);
                height = be(at + 12);
                assert_eq!(data[8], 8, "8-bit samples");
                channels = match data[9] {
                    2 => 3,
                    6 => 4,
                    t => panic!("PNG colour type {t} (truecolour expected)"),
                };
                assert_eq!(data[12], 0, "not interlaced");
            }
            b"IDAT" => idat.extend_from_slice(data),
            _ => {}
        }
        at += 12 + len;
    }
    let mut raw = Vec::new();
    flate2::read::ZlibDecoder::new(&idat[..])
        .read_to_end(&mut raw)
        .unwrap();
    let stride = width * channels;
    assert_eq!(raw.len(), height * (stride + 1), "pixel rows");
    let mut prev = vec![0u8; stride];
    let mut rgb = Vec::with_capacity(width * height);
    for row in raw.chunks(stride + 1) {
        let (filter, line) = (row[0], &row[1..]);
        let mut cur = vec![0u8; stride];
        for i in 0..stride {
            let a = if i >= channels { cur[i - channels] } else { 0 } as i16;
            let up = prev[i] as i16;
            let c = if i >= channels { prev[i - channels] } else { 0 } as i16;
            let pred = match filter {
                0 => 0,
                1 => a,
                2 => up,
                3 => (a + up) / 2,
                4 => {
                    let p = a + up - c;
                    let (pa, pb, pc) = ((p - a).abs(), (p - up).abs(), (p - c).abs());
                    if pa <= pb && pa <= pc {
                        a
                    } else if pb <= pc {
                        up
                    } else {
                        c
                    }
                }
                f => panic!("PNG row filter {f}"),
            };
            cur[i] = line[i].wrapping_add(pred as u8);
        }
        rgb.extend(cur.chunks(channels).map(|p| [p[0], p[1], p[2]]));
        prev = cur;
    }
    Image { width, height, rgb }
}

/// `#rrggbb` to its bytes.
pub fn hex(c: &str) -> [u8; 3] {
    let v = u32::from_str_radix(c.trim_start_matches('#'), 16).unwrap();
    [(v >> 16) as u8, (v >> 8) as u8, v as u8]
}

/// Pixels within 3 levels per channel of `colour`.
pub fn count(img: &Image, colour: [u8; 3]) -> usize {
    img.rgb
        .iter()
        .filter(|p| (0..3).all(|k| (p[k] as i16 - colour[k] as i16).abs() <= 3))
        .count()
}

/// Joint names in SDK order with a standing pose (x, y metres around SpineBase).
const POSE: [(&str, f64, f64); 25] = [
    ("SpineBase", 0.0, 0.0),
    ("SpineMid", 0.0, 0.3),
    ("Neck", 0.0, 0.6),
    ("Head", 0.0, 0.75),
    ("ShoulderLeft", 0.18, 0.52),
    ("ElbowLeft", 0.25, 0.27),
    ("WristLeft", 0.28, 0.05),
    ("HandLeft", 0.29, -0.02),
    ("ShoulderRight", -0.18, 0.52),
    ("ElbowRight", -0.25, 0.27),
    ("WristRight", -0.28, 0.05),
    ("HandRight", -0.29, -0.02),
    ("HipLeft", 0.09, -0.02),
    ("KneeLeft", 0.1, -0.45),
    ("AnkleLeft", 0.1, -0.85),
    ("FootLeft", 0.1, -0.9),
    ("HipRight", -0.09, -0.02),
    ("KneeRight", -0.1, -0.45),
    ("AnkleRight", -0.1, -0.85),
    ("FootRight", -0.1, -0.9),
    ("SpineShoulder", 0.0, 0.52),
    ("HandTipLeft", 0.3, -0.1),
    ("ThumbLeft", 0.26, -0.03),
    ("HandTipRight", -0.3, -0.1),
    ("ThumbRight", -0.26, -0.03),
];

/// A 30 Hz canonical CSV of a body 2.5 m from the sensor swaying its arms; `noise` metres of
/// deterministic jitter; HandLeft inferred every fifth frame.
pub fn body_csv(path: &Path, frames: usize, noise: f64) {
    let mut s = String::from("time");
    for (j, _, _) in POSE {
        s.push_str(&format!(",{j}_x,{j}_y,{j}_z,{j}_state"));
    }
    s.push('\n');
    let mut rng: u64 = 0x9e37_79b9_7f4a_7c15;
    let mut jitter = || {
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        ((rng >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 2.0 * noise
    };
    for i in 0..frames {
        let t = i as f64 / 30.0;
        s.push_str(&format!("{t:.6}"));
        for (k, (name, x, y)) in POSE.iter().enumerate() {
            let arm = name.contains("Wrist") || name.contains("Hand") || name.contains("Thumb");
            let sway = if arm { 0.1 * (2.0 * t).sin() } else { 0.0 };
            let state = if k == 7 && i % 5 == 0 { 1 } else { 2 };
            s.push_str(&format!(
                ",{:.6},{:.6},{:.6},{state}",
                x + sway + jitter(),
                0.9 + y + jitter(),
                2.5 + jitter()
            ));
        }
        s.push('\n');
    }
    std::fs::write(path, s).unwrap();
}

/// A headless Chromium driven over the DevTools protocol (CDP, JSON over a WebSocket), for
/// pages that need time, such as a live stream: a screenshot on the command line is taken
/// as soon as the page has loaded, before any frame can have arrived.
pub struct Devtools {
    child: std::process::Child,
    ws: tungstenite::WebSocket<tungstenite::stream::MaybeTlsStream<std::net::TcpStream>>,
    next_id: u64,
    session: String,
    /// Console errors and uncaught exceptions seen so far.
    pub errors: Vec<String>,
}

impl Devtools {
    /// Opens `url` in a new headless tab of `width` x `height`.
    pub fn open(chromium: &Path, dir: &Path, url: &str, size: (u32, u32)) -> Devtools {
        use std::io::BufRead;
        let mut cmd = headless(chromium, &dir.join("profile-devtools"));
        cmd.args(["--remote-debugging-port=0", "about:blank"])
            .stdin(std::process::Stdio::null())
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::piped());
        let mut child = cmd.spawn().expect("starting chromium");
        let (tx, rx) = std::sync::mpsc::channel();
        let err = child.stderr.take().unwrap();
        std::thread::spawn(move || {
            for l in std::io::BufReader::new(err).lines().map_while(Result::ok) {
                let _ = tx.send(l);
            }
        });
        let start = std::time::Instant::now();
        let endpoint = loop {
            let l = rx
                .recv_timeout(Duration::from_secs(60))
                .expect("chromium announces its DevTools endpoint");
            if let Some(u) = l.strip_prefix("DevTools listening on ") {
                break u.trim().to_string();
            }
            assert!(
                start.elapsed() < Duration::from_secs(60),
                "no DevTools endpoint"
            );
        };
        let (mut ws, _) = tungstenite::connect(&endpoint).expect("connecting to DevTools");
        if let tungstenite::stream::MaybeTlsStream::Plain(s) = ws.get_mut() {
            s.set_read_timeout(Some(Duration::from_secs(60))).unwrap();
        }
        let mut d = Devtools {
            child,
            ws,
            next_id: 0,
            session: String::new(),
            errors: Vec::new(),
        };
        let target = d.call(
            "Target.createTarget",
            serde_json::json!({"url": "about:blank"}),
        );
        let target = target["targetId"].as_str().unwrap().to_string();
        let attached = d.call(
            "Target.attachToTarget",
            serde_json::json!({"targetId": target, "flatten": true}),
        );
        d.session = attached["sessionId"].as_str().unwrap().to_string();
        d.call("Runtime.enable", serde_json::json!({}));
        d.call("Page.enable", serde_json::json!({}));
        d.call(
            "Emulation.setDeviceMetricsOverride",
            serde_json::json!({"width": size.0, "height": size.1, "deviceScaleFactor": 1, "mobile": false}),
        );
        d.call("Page.navigate", serde_json::json!({"url": url}));
        d
    }

    /// Sends a command (to the tab once attached) and returns its result, noting console
    /// errors and exceptions among the events that arrive meanwhile.
    pub fn call(&mut self, method: &str, params: serde_json::Value) -> serde_json::Value {
        self.next_id += 1;
        let id = self.next_id;
        let mut msg = serde_json::json!({"id": id, "method": method, "params": params});
        if !self.session.is_empty() {
            msg["sessionId"] = self.session.clone().into();
        }
        self.ws
            .send(tungstenite::Message::text(msg.to_string()))
            .unwrap();
        loop {
            let m = match self.ws.read().expect("DevTools reply") {
                tungstenite::Message::Text(t) => t,
                _ => continue,
            };
            let v: serde_json::Value = serde_json::from_str(&m).unwrap();
            match v["method"].as_str() {
                Some("Runtime.exceptionThrown") => self
                    .errors
                    .push(v["params"]["exceptionDetails"].to_string()),
                Some("Runtime.consoleAPICalled") if v["params"]["type"] == "error" => {
                    self.errors.push(v["params"]["args"].to_string())
                }
                _ => {}
            }
            if v["id"] == id {
                assert!(v.get("error").is_none(), "{method}: {v}");
                return v["result"].clone();
            }
        }
    }

    /// The value of a JavaScript expression in the page.
    pub fn eval(&mut self, expr: &str) -> serde_json::Value {
        let r = self.call(
            "Runtime.evaluate",
            serde_json::json!({"expression": expr, "returnByValue": true}),
        );
        r["result"]["value"].clone()
    }

    /// A PNG of the tab.
    pub fn screenshot(&mut self) -> Vec<u8> {
        let r = self.call(
            "Page.captureScreenshot",
            serde_json::json!({"format": "png"}),
        );
        base64(r["data"].as_str().unwrap())
    }
}

impl Drop for Devtools {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// Standard base64 (RFC 4648, padded) to bytes.
pub fn base64(s: &str) -> Vec<u8> {
    let val = |c: u8| -> u32 {
        match c {
            b'A'..=b'Z' => (c - b'A') as u32,
            b'a'..=b'z' => (c - b'a' + 26) as u32,
            b'0'..=b'9' => (c - b'0' + 52) as u32,
            b'+' => 62,
            b'/' => 63,
            _ => panic!("not base64: {c}"),
        }
    };
    let mut out = Vec::with_capacity(s.len() / 4 * 3);
    for chunk in s.as_bytes().chunks(4) {
        let pad = chunk.iter().filter(|&&c| c == b'=').count();
        let mut n = 0u32;
        for &c in chunk {
            n = n << 6 | if c == b'=' { 0 } else { val(c) };
        }
        let bytes = [(n >> 16) as u8, (n >> 8) as u8, n as u8];
        out.extend_from_slice(&bytes[..3 - pad]);
    }
    out
}
