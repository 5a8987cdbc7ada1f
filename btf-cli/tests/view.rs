//! `btf view` end to end: its HTTP routes over plain TCP, then the page in headless
//! Chromium (Debian's `chromium`, installed by scripts/chromium.sh) driven over the
//! DevTools protocol: the picture of a fixed light and view against `btf render`, a
//! picked texel's ABRDF against `btf abrdf`.

mod common;
use common::ok;

use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use serde_json::{Value, json};

/// A child process killed when the test ends, pass or fail.
struct Killed(Child);

impl Drop for Killed {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// `btf view ARGS` on a free port; returns the process and its `127.0.0.1:PORT`.
fn serve(files: &[&Path]) -> (Killed, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_btf"))
        .arg("view")
        .args(files)
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .expect("btf view starts");
    let mut line = String::new();
    BufReader::new(child.stdout.take().unwrap()).read_line(&mut line).unwrap();
    let addr = line
        .split("http://")
        .nth(1)
        .and_then(|rest| rest.split('/').next())
        .unwrap_or_else(|| panic!("no URL in {line:?}"))
        .to_string();
    (Killed(child), addr)
}

/// One GET with the target sent byte for byte as given; the status and the body.
fn get(addr: &str, target: &str) -> (u16, Vec<u8>) {
    let mut s = TcpStream::connect(addr).unwrap();
    write!(s, "GET {target} HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\n\r\n").unwrap();
    let mut all = Vec::new();
    s.read_to_end(&mut all).unwrap();
    let split = all.windows(4).position(|w| w == b"\r\n\r\n").expect("a response head");
    let head = String::from_utf8_lossy(&all[..split]);
    let status = head.split_whitespace().nth(1).unwrap().parse().unwrap();
    (status, all[split + 4..].to_vec())
}

/// A 16×16 leather at hemi3x8 (19 × 19 directions) as BDI.
fn material(dir: &Path) -> PathBuf {
    let path = dir.join("leather.bdi");
    let p = path.to_str().unwrap();
    let args = ["synth", "--class", "leather", "--index", "12", "--size", "16"];
    ok(&[&args[..], &["--sampling", "hemi3x8", "--format", "bdi", "-o", p]].concat());
    path
}

#[test]
fn only_the_page_and_the_named_files_are_served() {
    let dir = tempfile::tempdir().unwrap();
    let file = material(dir.path());
    let (_server, addr) = serve(&[&file]);
    for ok_path in ["/", "/index.html", "/viewer.js", "/api/files", "/api/progress"] {
        assert_eq!(get(&addr, ok_path).0, 200, "{ok_path}");
    }
    let files: Value = serde_json::from_slice(&get(&addr, "/api/files").1).unwrap();
    assert_eq!(files["files"][0]["name"], "leather.bdi");
    let meta: Value =
        serde_json::from_slice(&get(&addr, "/api/file/0/meta?components=4").1).unwrap();
    assert_eq!((meta["components"].as_u64(), meta["rank"].as_u64()), (Some(4), Some(256)));
    let (status, data) = get(&addr, "/api/file/0/data?components=4");
    // f16: 3 channels × one quad of 4 components over 256 texels and 361 pairs.
    assert_eq!((status, data.len()), (200, 3 * 4 * (256 + 361) * 2));
    let name = file.file_name().unwrap().to_str().unwrap();
    for bad in [
        "/../Cargo.toml",
        "/..%2f..%2fCargo.toml",
        "/%2e%2e/%2e%2e/etc/passwd",
        "/%2E%2E%2F%2E%2E%2Fetc%2Fpasswd",
        "/viewer.js/../../../etc/passwd",
        "/etc/passwd",
        "//etc/passwd",
        "/assets/",
        "/api/",
        "/api/file/",
        "/api/file/1/meta",
        "/api/file/0/../../../etc/passwd",
        "/api/file/00000000000000000001/meta",
        "/api/file/-1/meta",
        "/api/file/0/other",
        &format!("/{name}"),
        &format!("/{}", file.display()),
        "http://example.invalid/etc/passwd",
    ] {
        let (status, body) = get(&addr, bad);
        assert_eq!(status, 404, "{bad}: {}", String::from_utf8_lossy(&body));
    }
    assert_eq!(get(&addr, "/api/file/0/meta?crop=0,0,99,99").0, 500, "a crop outside the file");
    assert_eq!(get(&addr, "/api/file/0/meta?path=/etc/passwd").0, 400);
}

#[test]
fn bad_input_is_one_clear_error() {
    let out = common::btf(&["view", "/nonexistent/x.btf"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("/nonexistent/x.btf") && !err.contains("panick"), "{err}");
    let dir = tempfile::tempdir().unwrap();
    let file = material(dir.path());
    let (_server, addr) = serve(&[&file]);
    let port = addr.rsplit(':').next().unwrap();
    let out = common::btf(&["view", file.to_str().unwrap(), "--port", port]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains(&format!("port {port}")) && err.contains("in use"), "{err}");
}

// ---- the DevTools protocol over a minimal WebSocket client (RFC 6455) ----------------

struct Cdp {
    stream: TcpStream,
    next: u64,
    session: Option<String>,
}

impl Cdp {
    fn connect(url: &str) -> Cdp {
        let rest = url.strip_prefix("ws://").expect("a ws:// URL");
        let (host, path) = rest.split_once('/').unwrap();
        let mut stream = TcpStream::connect(host).unwrap();
        stream.set_read_timeout(Some(Duration::from_secs(300))).unwrap();
        write!(
            stream,
            "GET /{path} HTTP/1.1\r\nHost: {host}\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n\
             Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n\r\n"
        )
        .unwrap();
        let mut head = Vec::new();
        let mut byte = [0u8];
        while !head.ends_with(b"\r\n\r\n") {
            stream.read_exact(&mut byte).unwrap();
            head.push(byte[0]);
        }
        let head = String::from_utf8_lossy(&head);
        assert!(head.starts_with("HTTP/1.1 101"), "no WebSocket upgrade: {head}");
        Cdp { stream, next: 0, session: None }
    }

    fn send_frame(&mut self, opcode: u8, payload: &[u8]) {
        let mut frame = vec![0x80 | opcode];
        match payload.len() {
            n if n < 126 => frame.push(0x80 | n as u8),
            n if n < 65536 => {
                frame.push(0x80 | 126);
                frame.extend_from_slice(&(n as u16).to_be_bytes());
            }
            n => {
                frame.push(0x80 | 127);
                frame.extend_from_slice(&(n as u64).to_be_bytes());
            }
        }
        // Clients must mask; the key only has to differ between frames in spirit.
        let mask = (self.next as u32).wrapping_mul(2_654_435_761).to_be_bytes();
        frame.extend_from_slice(&mask);
        frame.extend(payload.iter().enumerate().map(|(i, b)| b ^ mask[i % 4]));
        self.stream.write_all(&frame).unwrap();
    }

    /// The next text message (fragments joined; pings answered).
    fn receive(&mut self) -> Value {
        let mut message = Vec::new();
        loop {
            let mut h = [0u8; 2];
            self.stream.read_exact(&mut h).expect("a frame from chromium in time");
            let (fin, opcode) = (h[0] & 0x80 != 0, h[0] & 0x0f);
            let len = match h[1] & 0x7f {
                126 => {
                    let mut b = [0u8; 2];
                    self.stream.read_exact(&mut b).unwrap();
                    u16::from_be_bytes(b) as usize
                }
                127 => {
                    let mut b = [0u8; 8];
                    self.stream.read_exact(&mut b).unwrap();
                    u64::from_be_bytes(b) as usize
                }
                n => n as usize,
            };
            let mut payload = vec![0u8; len];
            self.stream.read_exact(&mut payload).unwrap();
            match opcode {
                9 => self.send_frame(10, &payload),
                8 => panic!("chromium closed the DevTools connection"),
                _ => message.extend_from_slice(&payload),
            }
            if fin && (opcode == 0 || opcode == 1) {
                return serde_json::from_slice(&message).unwrap();
            }
        }
    }

    /// One command; its result (events in between are skipped).
    fn call(&mut self, method: &str, params: Value) -> Value {
        self.next += 1;
        let mut msg = json!({ "id": self.next, "method": method, "params": params });
        if let Some(s) = &self.session {
            msg["sessionId"] = json!(s);
        }
        self.send_frame(1, msg.to_string().as_bytes());
        loop {
            let reply = self.receive();
            if reply["id"].as_u64() == Some(self.next) {
                assert!(reply.get("error").is_none(), "{method}: {}", reply["error"]);
                return reply["result"].clone();
            }
        }
    }

    /// Evaluates `expression` in the page, awaiting a promise; its value.
    fn eval(&mut self, expression: &str) -> Value {
        let r = self.call(
            "Runtime.evaluate",
            json!({ "expression": expression, "awaitPromise": true, "returnByValue": true }),
        );
        if let Some(e) = r.get("exceptionDetails") {
            panic!("{expression}: {}", e["exception"]["description"].as_str().unwrap_or("?"));
        }
        r["result"]["value"].clone()
    }
}

/// Chromium as scripts/chromium.sh installs it (or `BTF_CHROMIUM`).
fn chromium_binary() -> PathBuf {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scripts/chromium.sh");
    let out = Command::new("bash").arg(&script).output().expect("scripts/chromium.sh runs");
    assert!(
        out.status.success(),
        "scripts/chromium.sh failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    PathBuf::from(String::from_utf8(out.stdout).unwrap().trim())
}

/// Headless Chromium with software GL (SwiftShader); the process and a page session.
fn browser(profile: &Path) -> (Killed, Cdp) {
    let mut child = Command::new(chromium_binary())
        .args([
            "--headless=new",
            "--no-sandbox",
            "--use-angle=swiftshader",
            "--enable-unsafe-swiftshader",
            "--force-device-scale-factor=1",
            "--window-size=1400,1000",
            "--no-first-run",
            "--no-default-browser-check",
            "--remote-debugging-port=0",
            "about:blank",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("chromium starts");
    let stderr = BufReader::new(child.stderr.take().unwrap());
    let (tx, rx) = std::sync::mpsc::channel();
    // Chromium keeps logging to stderr; a thread drains it so it never blocks.
    std::thread::spawn(move || {
        for line in stderr.lines().map_while(Result::ok) {
            if let Some(url) = line.strip_prefix("DevTools listening on ") {
                let _ = tx.send(url.trim().to_string());
            }
        }
    });
    let url = rx.recv_timeout(Duration::from_secs(60)).expect("chromium's DevTools URL");
    let child = Killed(child);
    let mut cdp = Cdp::connect(&url);
    let target = cdp.call("Target.createTarget", json!({ "url": "about:blank" }));
    let attached = cdp
        .call("Target.attachToTarget", json!({ "targetId": target["targetId"], "flatten": true }));
    cdp.session = Some(attached["sessionId"].as_str().unwrap().to_string());
    (child, cdp)
}

fn open(cdp: &mut Cdp, url: &str) {
    cdp.call("Page.enable", json!({}));
    cdp.call("Page.navigate", json!({ "url": url }));
    let start = Instant::now();
    while cdp.eval("typeof window.btfViewer") != "object" {
        assert!(start.elapsed() < Duration::from_secs(60), "the page did not load");
        std::thread::sleep(Duration::from_millis(100));
    }
    cdp.eval("btfViewer.ready.then(() => true)");
}

/// The canvas as the browser shows it, decoded.
fn screenshot(cdp: &mut Cdp) -> image::RgbImage {
    let rect = cdp.eval(
        "(() => { const r = document.getElementById('view').getBoundingClientRect(); \
         return { x: r.x, y: r.y, width: r.width, height: r.height }; })()",
    );
    let shot = cdp.call(
        "Page.captureScreenshot",
        json!({ "format": "png", "clip": {
            "x": rect["x"], "y": rect["y"], "width": rect["width"], "height": rect["height"],
            "scale": 1 } }),
    );
    let png = base64_decode(shot["data"].as_str().unwrap());
    image::load_from_memory(&png).unwrap().to_rgb8()
}

fn base64_decode(s: &str) -> Vec<u8> {
    let value = |c: u8| match c {
        b'A'..=b'Z' => c - b'A',
        b'a'..=b'z' => c - b'a' + 26,
        b'0'..=b'9' => c - b'0' + 52,
        b'+' => 62,
        b'/' => 63,
        _ => panic!("not base64: {c}"),
    };
    let digits: Vec<u8> = s.bytes().filter(|&c| c != b'=').map(value).collect();
    let mut out = Vec::with_capacity(digits.len() * 3 / 4);
    for chunk in digits.chunks(4) {
        let n =
            chunk.iter().enumerate().fold(0u32, |n, (i, &d)| n | (u32::from(d) << (18 - 6 * i)));
        out.extend_from_slice(&n.to_be_bytes()[1..chunk.len()]);
    }
    out
}

#[test]
fn the_page_renders_as_btf_render_and_picks_as_btf_abrdf() {
    let dir = tempfile::tempdir().unwrap();
    let bdi = material(dir.path());
    // The same as a DFMF with every component: the page uses the file's own factors and
    // decodes colour model 11 on the GPU.
    let dfmf = dir.path().join("leather.btf");
    ok(&["convert", bdi.to_str().unwrap(), dfmf.to_str().unwrap()]);
    let (_server, addr) = serve(&[&bdi, &dfmf]);
    let (_chromium, mut cdp) = browser(&dir.path().join("profile"));
    // Every component (rank 256) in f32: the factors reproduce the file to f32 rounding
    // (the BDI's from the SVD; the DFMF's are its stored f16 planes, sent exactly), so
    // what remains to differ is the GPU's arithmetic, not a truncation.
    open(&mut cdp, &format!("http://{addr}/?components=256&precision=f32&exposure=3"));
    let size = 256;
    let (light, camera, exposure) = ([50.0, -30.0], [35.0, -90.0], 3.0);
    assert_eq!(cdp.eval("btfViewer.meta(0).source"), "factorised for viewing");
    assert_eq!(cdp.eval("btfViewer.meta(1).source"), "the file's factors");
    assert_eq!(cdp.eval("btfViewer.meta(1).model11"), true);
    let cases = [(&bdi, false, "sphere"), (&bdi, false, "plane"), (&dfmf, true, "sphere")];
    for (file, show_b, shape) in cases {
        cdp.eval(&format!(
            "btfViewer.set({{ shape: '{shape}', light: [{}, {}], camera: [{}, {}], exposure: \
             {exposure}, size: {size}, tiling: 1, layout: 'single', showB: {show_b} }})",
            light[0], light[1], camera[0], camera[1]
        ));
        let shot = screenshot(&mut cdp);
        let reference = dir.path().join(format!("{shape}-{show_b}.png"));
        ok(&[
            "render",
            file.to_str().unwrap(),
            "--shape",
            shape,
            "--light",
            &format!("{},{}", light[0], light[1]),
            "--view",
            &format!("{},{}", camera[0], camera[1]),
            "--pixels",
            &size.to_string(),
            // The page shades one ray per pixel.
            "--samples",
            "1",
            "--exposure",
            &exposure.to_string(),
            "-o",
            reference.to_str().unwrap(),
        ]);
        let reference = image::open(&reference).unwrap().to_rgb8();
        assert_eq!(shot.dimensions(), reference.dimensions(), "{shape}");
        // Tolerance. Both pictures are the sRGB encoding of the same interpolated values
        // rounded to 8 bits; the viewer's differ from the renderer's by the f32 rounding of
        // the factorisation and of the shader's sums (~1e-6 relative), which can move a
        // value across a rounding boundary: at most 1 level. Where a pixel's texel, the
        // shape's silhouette or the local horizon is decided by a comparison, f32 against
        // f64 can decide the other way for a pixel within rounding of the boundary (~1e-6
        // of a texel); such pixels are a tiny fraction of the picture, bounded here by
        // 0.2 % of the pixels, and may differ by anything.
        let mut off = 0;
        let mut lit = 0;
        for (a, b) in shot.pixels().zip(reference.pixels()) {
            let d = a.0.iter().zip(b.0).map(|(x, y)| x.abs_diff(y)).max().unwrap();
            off += usize::from(d > 1);
            lit += usize::from(b.0.iter().any(|&c| c > 0));
        }
        let pixels = (size * size) as f64;
        assert!(lit as f64 > 0.25 * pixels, "{shape}: the picture is mostly black");
        assert!(off as f64 <= 0.002 * pixels, "{shape}: {off} pixels differ by more than 1 level");
    }

    // A click on the plane, for each file: its texel and ABRDF against `btf abrdf`.
    for (file, show_b) in [(&bdi, false), (&dfmf, true)] {
        cdp.eval(&format!("btfViewer.set({{ shape: 'plane', showB: {show_b} }})"));
        check_pick(&mut cdp, file, size);
    }
}

fn check_pick(cdp: &mut Cdp, file: &Path, size: usize) {
    let picked = cdp.eval(&format!("btfViewer.pick({}, {})", size / 2 + 10, size / 2 - 20));
    let texel = [picked["texel"][0].as_u64().unwrap(), picked["texel"][1].as_u64().unwrap()];
    let truth: Value = serde_json::from_str(&ok(&[
        "abrdf",
        file.to_str().unwrap(),
        "--texel",
        &format!("{},{}", texel[0], texel[1]),
        "--json",
    ]))
    .unwrap();
    let flat = |v: &Value| -> Vec<f64> {
        v.as_array()
            .unwrap()
            .iter()
            .flat_map(|l| l.as_array().unwrap().iter())
            .flat_map(|c| c.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()))
            .collect()
    };
    let (got, want) = (flat(&picked["values"]), flat(&truth["values"]));
    assert_eq!(got.len(), 19 * 19 * 3);
    assert_eq!(got.len(), want.len());
    // Tolerance: the texel's values rebuilt from 256 f32 products (each factor within
    // f32 rounding of the exact SVD, ~6e-8 relative to the largest value it carries):
    // errors below 256·6e-8 ≈ 1.5e-5 of the largest value; 1e-4 leaves room for the SVD's
    // own rounding in f64 and for nothing else.
    let peak = want.iter().fold(0f64, |m, x| m.max(x.abs()));
    let worst = got.iter().zip(&want).fold(0f64, |m, (a, b)| m.max((a - b).abs()));
    assert!(peak > 0.0);
    assert!(worst <= 1e-4 * peak, "ABRDF of texel {texel:?}: {worst} against a peak of {peak}");
}

#[test]
fn two_files_side_by_side_and_their_difference() {
    let dir = tempfile::tempdir().unwrap();
    let file = material(dir.path());
    // The file against a 4-component DFMF of itself: the same material, visibly not equal.
    let truncated = dir.path().join("leather4.btf");
    ok(&["convert", file.to_str().unwrap(), truncated.to_str().unwrap(), "--components", "4"]);
    let (_server, addr) = serve(&[&file, &truncated]);
    let (_chromium, mut cdp) = browser(&dir.path().join("profile"));
    open(&mut cdp, &format!("http://{addr}/?components=32&exposure=3"));
    let size = 128u32;
    let set = |cdp: &mut Cdp, layout: &str, diff: u32| {
        cdp.eval(&format!(
            "btfViewer.set({{ shape: 'plane', light: [40, 20], camera: [30, -90], size: {size}, \
             layout: '{layout}', diffScale: {diff} }})"
        ));
        screenshot(cdp)
    };
    let side = set(&mut cdp, "side", 4);
    assert_eq!(side.dimensions(), (2 * size, size));
    let diff = set(&mut cdp, "diff", 4);
    assert_eq!(diff.dimensions(), (3 * size, size));
    // The panels A and B are the two files: the same picture up to the truncation, which
    // the difference panel shows; ×16 of it is brighter than ×4 wherever it is not black.
    let energy = |img: &image::RgbImage| -> u64 {
        img.enumerate_pixels()
            .filter(|(x, _, _)| *x >= 2 * size)
            .map(|(_, _, p)| p.0.iter().map(|&c| u64::from(c)).sum::<u64>())
            .sum()
    };
    let brighter = set(&mut cdp, "diff", 16);
    assert!(energy(&diff) > 0, "two different files differ");
    assert!(energy(&brighter) > energy(&diff), "×16 shows more than ×4");
    let same: u64 = (0..size)
        .flat_map(|y| (0..size).map(move |x| (x, y)))
        .map(|(x, y)| {
            let (a, b) = (diff.get_pixel(x, y).0, diff.get_pixel(x + size, y).0);
            a.iter().zip(b).map(|(p, q)| u64::from(p.abs_diff(q))).sum::<u64>()
        })
        .sum();
    assert!(same > 0, "panel B shows the second file");
}

/// Measurements and the README's screenshot, by hand:
/// `BTF_VIEW_FILES=a.btf[,b.btf] [BTF_VIEW_QUERY=components=16] [BTF_VIEW_SET='{...}']
/// [BTF_VIEW_PICK=X,Y] [BTF_VIEW_SCREENSHOT=viewer.png] cargo test --release -p btf-cli --test view -- --ignored
/// measure --nocapture`: time to the first frame, then the mean frame time at 512×512.
#[test]
#[ignore = "a measurement on files named by BTF_VIEW_FILES"]
#[allow(clippy::print_stderr)]
fn measure() {
    let files: Vec<PathBuf> = std::env::var("BTF_VIEW_FILES")
        .expect("BTF_VIEW_FILES")
        .split(',')
        .map(PathBuf::from)
        .collect();
    let files: Vec<&Path> = files.iter().map(PathBuf::as_path).collect();
    let query = std::env::var("BTF_VIEW_QUERY").unwrap_or_else(|_| "components=16".into());
    let dir = tempfile::tempdir().unwrap();
    let (_server, addr) = serve(&files);
    let (_chromium, mut cdp) = browser(&dir.path().join("profile"));
    let start = Instant::now();
    open(&mut cdp, &format!("http://{addr}/?{query}"));
    let wall = start.elapsed().as_secs_f64();
    let timing = cdp.eval("btfViewer.timing()");
    eprintln!(
        "first frame {} ms after navigation ({wall:.2} s from the navigate command)",
        timing["firstFrameMs"]
    );
    cdp.eval("btfViewer.set({ size: 512, layout: 'single', shape: 'sphere' })");
    let ms = cdp.eval("btfViewer.frameTime(10)");
    eprintln!("frame time at 512×512: {ms} ms (mean of 10)");
    if let Ok(set) = std::env::var("BTF_VIEW_SET") {
        cdp.eval(&format!("btfViewer.set({set})"));
    }
    if let Ok(at) = std::env::var("BTF_VIEW_PICK") {
        cdp.eval(&format!("btfViewer.pick({at})"));
    }
    if let Ok(out) = std::env::var("BTF_VIEW_SCREENSHOT") {
        // Tall enough for the whole side column, the ABRDF included.
        cdp.call(
            "Emulation.setDeviceMetricsOverride",
            json!({ "width": 1400, "height": 1160, "deviceScaleFactor": 1, "mobile": false }),
        );
        let shot = cdp.call("Page.captureScreenshot", json!({ "format": "png" }));
        std::fs::write(&out, base64_decode(shot["data"].as_str().unwrap())).unwrap();
        eprintln!("wrote {out}");
    }
}
