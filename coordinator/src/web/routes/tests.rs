//! The router over a real loopback socket, with a stand-in for the swarm
//! thread (it plans each formation and counts them; no processes).

use super::*;
use crate::study::store::Study;
use crate::web::live::LiveState;
use crate::web::state::{App, STUDY_TOKEN};
use crate::web::swarm::{Formed, Live};
use crate::web::upload::Planner;
use planner::formation::{FormationParams, plan_formation};
use planner::targets::TargetParams;
use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::mpsc;
use swarm_msgs::Vec2;
use tokio::sync::{Semaphore, watch};

const TRIANGLE: &[u8] = include_bytes!("../../../../examples/sketches/triangle.png");
const FOREIGN: &str = "http://evil.example";

struct Server {
    addr: SocketAddr,
    app: AppState,
    /// Formations the swarm was asked for.
    formed: Arc<AtomicUsize>,
}

impl Server {
    fn own_origin(&self) -> String {
        format!("http://{}", self.addr)
    }

    async fn post(&self, path: &str, headers: &[(&str, &str)], body: &[u8]) -> (u16, String) {
        request(self.addr, path, headers, body).await
    }
}

/// Answers every `Form` as the swarm thread would, without robots.
fn fake_swarm(commands: mpsc::Receiver<SwarmCommand>, formed: Arc<AtomicUsize>) {
    std::thread::spawn(move || {
        let positions: Vec<Vec2> = (0..13)
            .map(|k| Vec2::new(-1.2 + 0.2 * k as f64, -0.8))
            .collect();
        while let Ok(SwarmCommand::Form { targets, reply, .. }) = commands.recv() {
            let epoch = formed.fetch_add(1, Ordering::SeqCst) as u64 + 1;
            let formed = plan_formation(&targets, &positions, &[], &FormationParams::default())
                .map(|formation| Formed {
                    epoch,
                    formation,
                    view: serde_json::json!({"placement": null, "outline": []}),
                })
                .map_err(|e| ApiError::drawing(e.to_string()));
            let _ = reply.send(formed);
        }
    });
}

async fn serve(study: Option<&Path>) -> Server {
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let addr = listener.local_addr().unwrap();
    let (commands, rx) = mpsc::channel();
    let formed = Arc::new(AtomicUsize::new(0));
    fake_swarm(rx, Arc::clone(&formed));
    let (_, live) = watch::channel(Arc::new(Live {
        frame: "{}".into(),
        view: super::super::live::Frame::new(0, &[], LiveState::Idle, String::new(), 0.0),
        state: LiveState::Idle,
        epoch: 0,
        formation: Arc::new("null".into()),
        report: Arc::new("null".into()),
    }));
    let app = Arc::new(App {
        planner: Planner {
            targets: TargetParams::default(),
            formation: FormationParams::default(),
            limits: Planner::web_limits(),
        },
        commands,
        live,
        study: study.map(|d| Study::open(d).unwrap()),
        config: serde_json::json!({}),
        hosts: Some(super::super::loopback_hosts(addr)),
        planning: Arc::new(Semaphore::new(MAX_CONCURRENT_PLANS)),
    });
    let routes = router(Arc::clone(&app));
    tokio::spawn(async move { axum::serve(listener, routes).await });
    Server { addr, app, formed }
}

/// `POST path` with `headers` (Host is the server's address), as raw
/// HTTP/1.1 from a blocking thread: the status and the body.
async fn request(
    addr: SocketAddr,
    path: &str,
    headers: &[(&str, &str)],
    body: &[u8],
) -> (u16, String) {
    use std::io::{Read, Write};
    let mut head = format!(
        "POST {path} HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\nContent-Length: {}\r\n",
        body.len()
    );
    for (name, value) in headers {
        head += &format!("{name}: {value}\r\n");
    }
    head += "\r\n";
    let mut message = head.into_bytes();
    message.extend_from_slice(body);
    let exchange = tokio::task::spawn_blocking(move || {
        let mut tcp = std::net::TcpStream::connect(addr).unwrap();
        tcp.set_read_timeout(Some(Duration::from_secs(30))).unwrap();
        tcp.write_all(&message).unwrap();
        let mut out = Vec::new();
        tcp.read_to_end(&mut out)
            .expect("the server answered within 30 s");
        String::from_utf8_lossy(&out).into_owned()
    });
    let text = exchange.await.unwrap();
    let status = text
        .get(9..12)
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("not an HTTP answer: {text}"));
    let body = text.split_once("\r\n\r\n").map_or("", |(_, b)| b);
    (status, body.to_string())
}

/// A fresh, empty study directory.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("sketchswarm-web-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn participants(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

fn is_refused_as_cross_site((status, body): &(u16, String)) -> bool {
    *status == 403 && body.contains("only from its own page")
}

#[tokio::test]
async fn another_sites_page_cannot_move_the_robots() {
    let s = serve(None).await;
    // What any web page can send without a CORS preflight: a text/plain
    // POST (here a real drawing), or a form.
    for path in ["/api/form", "/api/preview"] {
        for headers in [
            &[("origin", FOREIGN), ("content-type", "text/plain")][..],
            &[("origin", FOREIGN), ("content-type", "image/png")],
            &[
                ("sec-fetch-site", "cross-site"),
                ("content-type", "text/plain"),
            ],
            &[
                ("sec-fetch-site", "same-site"),
                ("content-type", "image/png"),
            ],
            &[("origin", "null"), ("content-type", "image/png")],
        ] {
            let answer = s.post(path, headers, TRIANGLE).await;
            assert!(
                is_refused_as_cross_site(&answer),
                "{path} {headers:?}: {answer:?}"
            );
        }
        // Neither header (an old browser, or a privacy extension that
        // strips them): the content type a page cannot send without a
        // preflight is required.
        for kind in ["text/plain", "application/x-www-form-urlencoded", ""] {
            let headers = [("content-type", kind)];
            let headers = if kind.is_empty() {
                &[][..]
            } else {
                &headers[..]
            };
            let (status, body) = s.post(path, headers, TRIANGLE).await;
            assert_eq!(status, 400, "{path} {kind}: {body}");
            assert!(body.contains("not a PNG or JPEG"), "{body}");
        }
    }
    assert_eq!(
        s.formed.load(Ordering::SeqCst),
        0,
        "the swarm was asked to form"
    );
}

#[tokio::test]
async fn another_sites_page_cannot_add_study_participants() {
    let dir = scratch("csrf-start");
    let s = serve(Some(&dir)).await;
    for headers in [
        &[("origin", FOREIGN), ("content-type", "text/plain")][..],
        &[("origin", FOREIGN), ("content-type", "application/json")],
        &[
            ("sec-fetch-site", "cross-site"),
            ("content-type", "text/plain"),
        ],
    ] {
        let answer = s.post("/api/study/start", headers, b"").await;
        assert!(is_refused_as_cross_site(&answer), "{headers:?}: {answer:?}");
    }
    for kind in [
        "text/plain",
        "application/x-www-form-urlencoded",
        "multipart/form-data",
    ] {
        let (status, body) = s
            .post("/api/study/start", &[("content-type", kind)], b"")
            .await;
        assert_eq!(status, 400, "{kind}: {body}");
        assert!(body.contains("from the study page"), "{body}");
    }
    assert_eq!(participants(&dir), Vec::<String>::new());

    // A real participant's answers cannot be sent by another site either.
    let (status, body) = s
        .post(
            "/api/study/start",
            &[("content-type", "application/json")],
            b"",
        )
        .await;
    assert_eq!(status, 200, "{body}");
    let token = serde_json::from_str::<serde_json::Value>(&body).unwrap()["token"]
        .as_str()
        .unwrap()
        .to_string();
    let answers = br#"{"answers": [4, 2, 4, 1, 5, 2, 4, 2, 4, 1]}"#;
    let answer = s
        .post(
            "/api/study/answers",
            &[
                ("origin", FOREIGN),
                ("content-type", "application/json"),
                (STUDY_TOKEN, &token),
            ],
            answers,
        )
        .await;
    assert!(is_refused_as_cross_site(&answer), "{answer:?}");
    let (status, body) = s
        .post(
            "/api/study/answers",
            &[("content-type", "text/plain"), (STUDY_TOKEN, &token)],
            answers,
        )
        .await;
    assert_eq!(status, 400, "{body}");
    assert!(!dir.join("P01").join("sus.json").exists());
    drop(s);
    let _ = std::fs::remove_dir_all(&dir);
}

#[tokio::test]
async fn the_page_and_curl_still_work() {
    let dir = scratch("csrf-page");
    let s = serve(Some(&dir)).await;
    let own = s.own_origin();
    // The page: Origin and Sec-Fetch-Site of its own, as Chromium sends.
    let page = |kind| {
        [
            ("origin", own.as_str()),
            ("sec-fetch-site", "same-origin"),
            ("content-type", kind),
        ]
    };
    let (status, body) = s
        .post("/api/study/start", &page("application/json"), b"")
        .await;
    assert_eq!(status, 200, "{body}");
    assert!(
        participants(&dir).is_empty(),
        "a participant's folder is made at the first drawing"
    );
    let token = serde_json::from_str::<serde_json::Value>(&body).unwrap()["token"]
        .as_str()
        .unwrap()
        .to_string();
    let with_token = |kind| {
        let mut h = page(kind).to_vec();
        h.push((STUDY_TOKEN, token.as_str()));
        h
    };
    let (status, body) = s
        .post("/api/preview", &with_token("image/png"), TRIANGLE)
        .await;
    assert_eq!(status, 200, "{body}");
    let (status, body) = s
        .post("/api/form", &with_token("image/png"), TRIANGLE)
        .await;
    assert_eq!(status, 200, "{body}");
    assert!(body.contains("\"drawing\":1"), "{body}");
    assert_eq!(participants(&dir), ["P01"]);
    assert_eq!(s.formed.load(Ordering::SeqCst), 1);
    let (status, body) = s
        .post(
            "/api/study/answers",
            &with_token("application/json"),
            br#"{"answers": [4, 2, 4, 1, 5, 2, 4, 2, 4, 1]}"#,
        )
        .await;
    assert_eq!(status, 200, "{body}");
    assert!(body.contains("82.5"), "{body}");

    // curl: no Origin, no Sec-Fetch-Site, the right content type (with
    // a parameter, in another case); Sec-Fetch-Site `none` (typed in
    // the address bar) passes too.
    for headers in [
        &[("content-type", "image/png")][..],
        &[("content-type", "Image/PNG; foo=bar")],
        &[("sec-fetch-site", "none"), ("content-type", "image/png")],
    ] {
        let (status, body) = s.post("/api/preview", headers, TRIANGLE).await;
        assert_eq!(status, 200, "{headers:?}: {body}");
    }
    let (status, body) = s
        .post(
            "/api/study/start",
            &[("content-type", "application/json")],
            b"",
        )
        .await;
    assert_eq!(status, 200, "{body}");
    assert_eq!(
        participants(&dir),
        ["P01"],
        "P02 has started but not drawn yet"
    );
    drop(s);
    let _ = std::fs::remove_dir_all(&dir);
}

#[tokio::test]
async fn a_full_planner_answers_503_at_once() {
    let s = serve(None).await;
    let page = [
        ("origin", s.own_origin()),
        ("content-type", "image/png".into()),
    ];
    let page: Vec<(&str, &str)> = page.iter().map(|(k, v)| (*k, v.as_str())).collect();
    // Every permit taken, as by MAX_CONCURRENT_PLANS decodes in flight.
    let held = Arc::clone(&s.app.planning)
        .try_acquire_many_owned(MAX_CONCURRENT_PLANS as u32)
        .unwrap();
    for path in ["/api/preview", "/api/form"] {
        let (status, body) = s.post(path, &page, TRIANGLE).await;
        assert_eq!(status, 503, "{path}: {body}");
        let json: serde_json::Value = serde_json::from_str(&body).unwrap();
        assert_eq!(json["error"], BUSY);
    }
    assert_eq!(s.formed.load(Ordering::SeqCst), 0);
    drop(held);
    let (status, body) = s.post("/api/preview", &page, TRIANGLE).await;
    assert_eq!(status, 200, "{body}");
    // Every permit is back once the decode is done.
    assert_eq!(s.app.planning.available_permits(), MAX_CONCURRENT_PLANS);
}

#[test]
fn origins_are_compared_as_the_browser_writes_them() {
    let headers = |pairs: &[(&'static str, &str)]| {
        let mut h = HeaderMap::new();
        for (k, v) in pairs {
            h.insert(*k, v.parse().unwrap());
        }
        h
    };
    for ok in [
        &[
            ("host", "127.0.0.1:8080"),
            ("origin", "http://127.0.0.1:8080"),
        ][..],
        &[
            ("host", "LOCALHOST:8080"),
            ("origin", "http://localhost:8080"),
        ],
        &[("host", "robots.lab:80"), ("origin", "http://robots.lab")],
        &[
            ("host", "[::1]:8080"),
            ("origin", "http://[::1]:8080"),
            ("sec-fetch-site", "same-origin"),
        ],
        &[("host", "127.0.0.1:8080")],
    ] {
        assert!(same_origin(&headers(ok)).is_ok(), "{ok:?}");
    }
    for bad in [
        &[
            ("host", "127.0.0.1:8080"),
            ("origin", "http://localhost:8080"),
        ][..],
        &[
            ("host", "127.0.0.1:8080"),
            ("origin", "https://127.0.0.1:8080"),
        ],
        &[
            ("host", "127.0.0.1:8080"),
            ("origin", "http://127.0.0.1:8081"),
        ],
        &[
            ("host", "127.0.0.1:8080"),
            ("origin", "http://127.0.0.1:8080.evil.example"),
        ],
        &[("origin", "http://127.0.0.1:8080")],
        &[
            ("host", "127.0.0.1:8080"),
            ("origin", "http://127.0.0.1:8080"),
            ("sec-fetch-site", "cross-site"),
        ],
    ] {
        let e = same_origin(&headers(bad)).unwrap_err();
        assert_eq!(e.status, StatusCode::FORBIDDEN, "{bad:?}");
    }
}

#[tokio::test]
async fn the_text_box_gets_its_text_as_a_png_and_refusals_in_words() {
    let s = serve(None).await;
    let own = s.own_origin();
    let page = [
        ("origin", own.as_str()),
        ("sec-fetch-site", "same-origin"),
        ("content-type", "application/json"),
    ];
    let (status, body) = s.post("/api/text", &page, br#"{"text": "GT"}"#).await;
    assert_eq!(status, 200, "{body}");
    assert!(
        body.as_bytes().starts_with(b"\x89PNG") || body.starts_with("\u{fffd}PNG"),
        "not a PNG: {} bytes",
        body.len()
    );
    let (status, body) = s.post("/api/text", &page, br#"{"text": ""}"#).await;
    assert_eq!(status, 422, "{body}");
    assert!(body.contains("Type some letters"), "{body}");
    let (status, body) = s.post("/api/text", &page, b"GT").await;
    assert_eq!(status, 400, "{body}");
    assert!(body.contains("not {"), "{body}");
    let foreign = [("origin", FOREIGN), ("content-type", "application/json")];
    let answer = s.post("/api/text", &foreign, br#"{"text": "GT"}"#).await;
    assert!(is_refused_as_cross_site(&answer), "{answer:?}");
    let plain = [("content-type", "text/plain")];
    let (status, body) = s.post("/api/text", &plain, br#"{"text": "GT"}"#).await;
    assert_eq!(status, 400, "{body}");
    assert_eq!(
        s.formed.load(Ordering::SeqCst),
        0,
        "a text formed by itself"
    );
}
