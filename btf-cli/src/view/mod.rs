//! The viewer's web server: the page and its scripts (embedded in the binary) and the data
//! endpoints of the files named on the command line, on 127.0.0.1. Routes are matched as
//! exact strings and no request ever reaches the file system by its path, so anything
//! else (another file, `..`, an encoded traversal, a directory) is a 404.

pub mod data;

use std::collections::HashMap;
use std::io::{BufRead, BufReader, Read, Write};
use std::net::{TcpListener, TcpStream};
use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use btf_io::{Flow, Progress};
use serde_json::{Value, json};

use data::{Prepared, Request};

const INDEX_HTML: &str = include_str!("../../assets/viewer/index.html");
const VIEWER_JS: &str = include_str!("../../assets/viewer/viewer.js");

/// Longest request head read (the page's requests are a line and a few headers).
const MAX_HEAD: usize = 16 * 1024;

/// One file on the command line and what its header says.
#[derive(Debug)]
pub struct Served {
    /// As given.
    pub path: PathBuf,
    /// `btf_io::inspect_any` of it.
    pub info: btf_io::BtfSummary,
}

/// The loading under way, for `/api/progress`.
#[derive(Debug, Default)]
struct Status {
    state: Mutex<(String, u64, u64)>,
}

impl Progress for Status {
    fn begin(&self, task: &str, total: u64) {
        *self.state.lock().unwrap_or_else(|e| e.into_inner()) = (task.to_string(), 0, total);
    }
    fn advance(&self, units: u64) -> Flow {
        self.state.lock().unwrap_or_else(|e| e.into_inner()).1 += units;
        Flow::Continue
    }
    fn finish(&self) {
        let mut s = self.state.lock().unwrap_or_else(|e| e.into_inner());
        s.1 = s.2;
    }
}

/// The server's state, shared by the connection threads.
#[derive(Debug)]
pub struct Viewer {
    files: Vec<Served>,
    cache: Mutex<HashMap<(usize, Request), Arc<Prepared>>>,
    /// One file is prepared at a time: two would double the memory for no gain.
    loading: Mutex<()>,
    status: Status,
}

struct Response {
    status: u16,
    kind: &'static str,
    body: Vec<u8>,
}

impl Response {
    fn json(status: u16, value: &Value) -> Response {
        Response { status, kind: "application/json", body: value.to_string().into_bytes() }
    }
    fn not_found() -> Response {
        Response { status: 404, kind: "text/plain; charset=utf-8", body: b"not found\n".to_vec() }
    }
    fn error(status: u16, message: &str) -> Response {
        Response::json(status, &json!({ "error": message }))
    }
}

impl Viewer {
    /// A viewer of these files.
    pub fn new(files: Vec<Served>) -> Viewer {
        Viewer {
            files,
            cache: Mutex::new(HashMap::new()),
            loading: Mutex::new(()),
            status: Status::default(),
        }
    }

    /// Serves on `listener` until the process ends (Ctrl-C: the CLI's handler exits).
    pub fn serve(self: Arc<Self>, listener: TcpListener) -> anyhow::Result<()> {
        for stream in listener.incoming() {
            let Ok(stream) = stream else { continue };
            let viewer = Arc::clone(&self);
            std::thread::spawn(move || {
                if let Err(e) = viewer.connection(stream) {
                    log::debug!("viewer connection: {e}");
                }
            });
        }
        Ok(())
    }

    fn connection(&self, stream: TcpStream) -> std::io::Result<()> {
        stream.set_read_timeout(Some(Duration::from_secs(30)))?;
        let mut reader = BufReader::new(stream.try_clone()?);
        let mut head = Vec::new();
        loop {
            let mut line = Vec::new();
            let n = reader.by_ref().take(MAX_HEAD as u64).read_until(b'\n', &mut line)?;
            if n == 0 || head.len() + n > MAX_HEAD {
                return Ok(());
            }
            let end = line == b"\r\n" || line == b"\n";
            head.extend_from_slice(&line);
            if end {
                break;
            }
        }
        let head = String::from_utf8_lossy(&head);
        let mut parts = head.lines().next().unwrap_or("").split_whitespace();
        let (method, target) = (parts.next().unwrap_or(""), parts.next().unwrap_or(""));
        let response = match method {
            "GET" | "HEAD" => self.route(target),
            _ => Response::error(405, "only GET is served"),
        };
        let mut out = stream;
        let reason = match response.status {
            200 => "OK",
            400 => "Bad Request",
            404 => "Not Found",
            405 => "Method Not Allowed",
            _ => "Internal Server Error",
        };
        write!(
            out,
            "HTTP/1.1 {} {reason}\r\nContent-Type: {}\r\nContent-Length: {}\r\n\
             Cache-Control: no-store\r\nX-Content-Type-Options: nosniff\r\nConnection: close\r\n\r\n",
            response.status,
            response.kind,
            response.body.len()
        )?;
        if method == "GET" {
            out.write_all(&response.body)?;
        }
        out.flush()
    }

    fn route(&self, target: &str) -> Response {
        let (path, query) = target.split_once('?').unwrap_or((target, ""));
        match path {
            "/" | "/index.html" => Response {
                status: 200,
                kind: "text/html; charset=utf-8",
                body: INDEX_HTML.as_bytes().to_vec(),
            },
            "/viewer.js" => Response {
                status: 200,
                kind: "text/javascript; charset=utf-8",
                body: VIEWER_JS.as_bytes().to_vec(),
            },
            "/api/files" => Response::json(200, &self.files_json()),
            "/api/progress" => {
                let (task, done, total) =
                    self.status.state.lock().unwrap_or_else(|e| e.into_inner()).clone();
                Response::json(200, &json!({ "task": task, "done": done, "total": total }))
            }
            _ => self.file_route(path, query).unwrap_or_else(Response::not_found),
        }
    }

    fn files_json(&self) -> Value {
        let per_file: Vec<Value> = self
            .files
            .iter()
            .enumerate()
            .map(|(i, f)| {
                let pairs = f.info.lights.len() * f.info.views.len();
                let crop = data::default_crop(
                    f.info.width,
                    f.info.height,
                    pairs * f.info.channels.len() * 4,
                    data::DEFAULT_BUDGET,
                );
                json!({
                    "index": i,
                    "name": f.path.file_name().map(|n| n.to_string_lossy().into_owned()),
                    "width": f.info.width,
                    "height": f.info.height,
                    "channels": f.info.channels,
                    "lights": f.info.lights.len(),
                    "views": f.info.views.len(),
                    "default_crop": [crop.x, crop.y, crop.width, crop.height],
                    "default_components": data::DEFAULT_COMPONENTS.min(pairs.min(crop.width * crop.height)),
                })
            })
            .collect();
        json!({ "files": per_file })
    }

    /// `/api/file/I/meta` and `/api/file/I/data`; `None` for any other path (a 404).
    fn file_route(&self, path: &str, query: &str) -> Option<Response> {
        let rest = path.strip_prefix("/api/file/")?;
        let (index, what) = rest.split_once('/')?;
        if index.is_empty() || !index.bytes().all(|b| b.is_ascii_digit()) || index.len() > 6 {
            return None;
        }
        let index: usize = index.parse().ok()?;
        if index >= self.files.len() || !matches!(what, "meta" | "data") {
            return None;
        }
        let request = match parse_query(query) {
            Ok(r) => r,
            Err(e) => return Some(Response::error(400, &e)),
        };
        Some(match self.prepared(index, request) {
            Ok(p) if what == "meta" => Response::json(200, &p.meta),
            Ok(p) => {
                Response { status: 200, kind: "application/octet-stream", body: p.blob.clone() }
            }
            Err(e) => Response::error(500, &format!("{e:#}")),
        })
    }

    fn prepared(&self, index: usize, request: Request) -> anyhow::Result<Arc<Prepared>> {
        let key = (index, request);
        if let Some(p) = self.cache.lock().unwrap_or_else(|e| e.into_inner()).get(&key) {
            return Ok(Arc::clone(p));
        }
        let _one = self.loading.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(p) = self.cache.lock().unwrap_or_else(|e| e.into_inner()).get(&key) {
            return Ok(Arc::clone(p));
        }
        let path = &self.files[index].path;
        log::info!("preparing {} ({request:?})", path.display());
        let prepared = Arc::new(data::prepare(path, &request, &self.status)?);
        let mut cache = self.cache.lock().unwrap_or_else(|e| e.into_inner());
        // Keep only what the page shows now: each file's latest request.
        cache.retain(|(i, _), _| *i != index);
        cache.insert(key, Arc::clone(&prepared));
        Ok(prepared)
    }
}

/// `crop=X,Y,W,H&components=K&precision=f16|f32`, every part optional.
fn parse_query(query: &str) -> Result<Request, String> {
    let mut request = Request { crop: None, components: None, half: true };
    for pair in query.split('&').filter(|p| !p.is_empty()) {
        let (key, value) = pair.split_once('=').unwrap_or((pair, ""));
        let value = &percent_decoded(value);
        match key {
            "crop" => {
                let c = crate::values::parse_crop(value)?;
                request.crop = Some([c.x, c.y, c.width, c.height]);
            }
            "components" => {
                let k: usize =
                    value.parse().map_err(|_| format!("components {value:?} is not a count"))?;
                if k == 0 {
                    return Err("at least one component is needed".into());
                }
                request.components = Some(k);
            }
            "precision" => {
                request.half = match value.as_str() {
                    "f16" => true,
                    "f32" => false,
                    _ => return Err(format!("precision {value:?}: f16 or f32")),
                }
            }
            _ => return Err(format!("unknown parameter {key:?}")),
        }
    }
    Ok(request)
}

/// A query value with `%XX` escapes decoded (browsers escape the crop's commas); the path
/// is never decoded, so an escaped `..` cannot name anything.
fn percent_decoded(value: &str) -> String {
    let bytes = value.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        let hex = bytes.get(i + 1..i + 3).and_then(|h| std::str::from_utf8(h).ok());
        match (bytes[i], hex.and_then(|h| u8::from_str_radix(h, 16).ok())) {
            (b'%', Some(b)) => {
                out.push(b);
                i += 3;
            }
            (b, _) => {
                out.push(b);
                i += 1;
            }
        }
    }
    String::from_utf8_lossy(&out).into_owned()
}

/// Listens on 127.0.0.1:`port` (0: a free port), the error naming the port.
pub fn bind(port: u16) -> anyhow::Result<TcpListener> {
    TcpListener::bind(("127.0.0.1", port)).map_err(|e| {
        if e.kind() == std::io::ErrorKind::AddrInUse {
            anyhow::anyhow!("port {port} on 127.0.0.1 is in use; choose another with --port")
        } else {
            anyhow::anyhow!("cannot listen on 127.0.0.1:{port}: {e}")
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn query_parsing_refuses_what_it_does_not_know() {
        let r = parse_query("crop=1,2,3,4&components=8&precision=f32").unwrap();
        assert_eq!(r.crop, Some([1, 2, 3, 4]));
        assert_eq!((r.components, r.half), (Some(8), false));
        assert!(parse_query("components=0").is_err());
        assert!(parse_query("path=../../etc/passwd").is_err());
        assert_eq!(parse_query("").unwrap().crop, None);
        assert_eq!(parse_query("crop=0%2C1%2c2%2C3").unwrap().crop, Some([0, 1, 2, 3]));
    }
}
