//! Cross-site request forgery on `coordinator serve`: another site's page
//! (any page the user visits) cannot move the real robots or add study
//! participants; the page's own requests, and curl's, still work. Plain
//! HTTP over a socket, no browser.

mod page;

use e2e::{read_json, scratch, serial};
use page::{Server, request};
use serde_json::Value;

const FOREIGN: &str = "http://evil.example";

fn epoch(url: &str) -> Value {
    let (status, body) = request(url, "GET", "/api/formation", &[], b"");
    assert_eq!(status, 200, "{body}");
    serde_json::from_str::<Value>(&body).unwrap()["epoch"].clone()
}

fn triangle() -> Vec<u8> {
    std::fs::read(e2e::sketch("triangle.png")).unwrap()
}

#[test]
fn another_sites_page_cannot_move_the_robots_but_the_page_and_curl_can() {
    let _g = serial();
    let server = Server::start(&["--robots", "3", "--seed", "1"]);
    let url = server.url.as_str();
    let own = url.trim_end_matches('/');
    let png = triangle();
    let before = epoch(url);

    // What a page elsewhere can send without a CORS preflight: a text/plain
    // POST carrying a real drawing.
    let (status, body) = request(
        url,
        "POST",
        "/api/form",
        &[("Origin", FOREIGN), ("Content-Type", "text/plain")],
        &png,
    );
    assert_eq!(status, 403, "{body}");
    assert!(body.contains("only from its own page"), "{body}");
    let (status, body) = request(
        url,
        "POST",
        "/api/form",
        &[
            ("Sec-Fetch-Site", "cross-site"),
            ("Content-Type", "text/plain"),
        ],
        &png,
    );
    assert_eq!(status, 403, "{body}");
    // With neither header, the wrong content type is refused.
    let (status, body) = request(
        url,
        "POST",
        "/api/form",
        &[("Content-Type", "text/plain")],
        &png,
    );
    assert_eq!(status, 400, "{body}");
    assert_eq!(epoch(url), before, "a refused drawing moved the robots");

    // The page's own request (as Chromium sends it), then curl's.
    let (status, body) = request(
        url,
        "POST",
        "/api/form",
        &[
            ("Origin", own),
            ("Sec-Fetch-Site", "same-origin"),
            ("Content-Type", "image/png"),
        ],
        &png,
    );
    assert_eq!(status, 200, "{body}");
    let first: Value = serde_json::from_str(&body).unwrap();
    let (status, body) = request(
        url,
        "POST",
        "/api/form",
        &[("Content-Type", "image/png")],
        &png,
    );
    assert_eq!(status, 200, "{body}");
    let second: Value = serde_json::from_str(&body).unwrap();
    assert!(
        second["epoch"].as_u64() > first["epoch"].as_u64(),
        "{first} {second}"
    );
    assert_eq!(epoch(url), second["epoch"]);
}

#[test]
fn another_sites_page_cannot_add_study_participants() {
    let _g = serial();
    let dir = scratch("csrf-study");
    let study = dir.join("study");
    let server = Server::start(&["--robots", "3", "--study", study.to_str().unwrap()]);
    let url = server.url.as_str();
    let own = url.trim_end_matches('/');
    for headers in [
        &[("Origin", FOREIGN), ("Content-Type", "text/plain")][..],
        &[
            ("Sec-Fetch-Site", "cross-site"),
            ("Content-Type", "application/x-www-form-urlencoded"),
        ],
    ] {
        let (status, body) = request(url, "POST", "/api/study/start", headers, b"x=1");
        assert_eq!(status, 403, "{headers:?}: {body}");
    }
    let (status, body) = request(
        url,
        "POST",
        "/api/study/start",
        &[("Content-Type", "text/plain")],
        b"",
    );
    assert_eq!(status, 400, "{body}");
    let stored = || -> Vec<String> {
        let mut names: Vec<String> = std::fs::read_dir(&study)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    };
    assert_eq!(
        stored(),
        Vec::<String>::new(),
        "a refused start stored something"
    );

    // The page's own start.
    let (status, body) = request(
        url,
        "POST",
        "/api/study/start",
        &[("Origin", own), ("Content-Type", "application/json")],
        b"",
    );
    assert_eq!(status, 200, "{body}");
    let started: Value = serde_json::from_str(&body).unwrap();
    assert_eq!(started["participant"], "P01");
    // The folder is made at the participant's first drawing or answers.
    assert_eq!(stored(), Vec::<String>::new());
    let token = started["token"].as_str().unwrap();
    let answers = br#"{"answers": [4, 2, 4, 1, 5, 2, 4, 2, 4, 1]}"#;
    let (status, body) = request(
        url,
        "POST",
        "/api/study/answers",
        &[
            ("Origin", FOREIGN),
            ("Content-Type", "application/json"),
            ("X-Study-Token", token),
        ],
        answers,
    );
    assert_eq!(status, 403, "{body}");
    assert_eq!(
        stored(),
        Vec::<String>::new(),
        "refused answers stored something"
    );
    let (status, body) = request(
        url,
        "POST",
        "/api/study/answers",
        &[
            ("Origin", own),
            ("Content-Type", "application/json"),
            ("X-Study-Token", token),
        ],
        answers,
    );
    assert_eq!(status, 200, "{body}");
    assert_eq!(stored(), ["P01"]);
    drop(server);
    let sus = read_json(&study.join("P01").join("sus.json"));
    assert_eq!(sus["sus"], 82.5, "{sus}");
    let _ = std::fs::remove_dir_all(&dir);
}
