//! `POST /api/target` end to end (gcs.md §1, §5): bad uploads — a non-image, a
//! truncated JPEG, a 30 MB file, a PNG whose header claims 20000x20000 — each get a clear 4xx
//! while the loop keeps processing frames (its counter in `/api/state` advances); a real CCP
//! photo (read at run time from `$PURSUIT_SHARED/data/persons/ccp`) gives the template and part
//! boxes, `template.png` decodes, `DELETE` clears it. Real simulator, link and HTTP on loopback.

use std::io::Cursor;

use pursuit_gcs::http::{multipart, request, upload};
use pursuit_gcs::images::png_bomb;
use pursuit_gcs::station::{start, TestStation};

/// POSTs `data` as the photo file part.
async fn post_photo(st: &TestStation, data: &[u8], ctype: &str) -> pursuit_gcs::http::Response {
    let (content_type, body) = multipart("photo", "photo.jpg", ctype, data);
    let (n, v) = TestStation::bearer();
    let headers = [(n, v.as_str()), ("Content-Type", content_type.as_str())];
    upload(st.addr, "POST", "/api/target", &headers, &body)
        .await
        .expect("upload request")
}

async fn frames(st: &TestStation) -> u64 {
    st.get_json("/api/state").await["loop"]["frames"]
        .as_u64()
        .expect("frame counter")
}

/// A JPEG of a generated pattern (no person in it).
fn pattern_jpeg() -> Vec<u8> {
    let img = image::RgbImage::from_fn(320, 240, |x, y| {
        image::Rgb([
            (x * 7 % 256) as u8,
            (y * 5 % 256) as u8,
            ((x + y) % 256) as u8,
        ])
    });
    let mut out = Cursor::new(Vec::new());
    img.write_to(&mut out, image::ImageFormat::Jpeg)
        .expect("encode");
    out.into_inner()
}

/// A flat grey JPEG: no gradient, so no person.
fn flat_jpeg() -> Vec<u8> {
    let img = image::RgbImage::from_pixel(320, 240, image::Rgb([128, 128, 128]));
    let mut out = Cursor::new(Vec::new());
    img.write_to(&mut out, image::ImageFormat::Jpeg)
        .expect("encode");
    out.into_inner()
}

/// A valid 1x1 PNG whose IHDR is rewritten (with a correct CRC) to claim 20000x20000: a few

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_uploads_get_a_clear_4xx_and_the_loop_keeps_running() {
    let st = start().await;
    st.wait_state("frames flowing", |s| s["loop"]["frames"].as_u64() > Some(2))
        .await;
    let jpeg = pattern_jpeg();
    let cases: Vec<(&str, Vec<u8>, u16, &str)> = vec![
        (
            "non-image",
            b"hello, this is not an image".to_vec(),
            415,
            "not_an_image",
        ),
        (
            "truncated JPEG",
            jpeg[..jpeg.len() / 2].to_vec(),
            422,
            "bad_image",
        ),
        ("30 MB file", vec![0xAB; 30 * 1024 * 1024], 413, "too_large"),
        ("20000x20000 PNG", png_bomb(), 413, "image_too_large"),
        ("JPEG without a person", flat_jpeg(), 422, "no_person"),
    ];
    for (what, data, status, code) in cases {
        let before = frames(&st).await;
        let resp = post_photo(&st, &data, "image/jpeg").await;
        assert_eq!(
            resp.status,
            status,
            "{what}: {:?}",
            String::from_utf8_lossy(&resp.body)
        );
        let json = resp.json();
        assert_eq!(json["error"], code, "{what}: {json}");
        assert!(
            json["detail"].as_str().is_some_and(|d| !d.is_empty()),
            "{what}"
        );
        st.wait_state(&format!("frames advance after the {what}"), |s| {
            s["loop"]["frames"].as_u64() > Some(before)
        })
        .await;
    }
    let target = st.get_json("/api/target").await;
    assert_eq!(target["error"], "not_found", "no target was set: {target}");
    assert_eq!(st.get_json("/api/state").await["loop"]["has_target"], false);

    let (n, v) = TestStation::bearer();
    let not_multipart = request(st.addr, "POST", "/api/target", &[(n, &v)], b"raw")
        .await
        .expect("request");
    assert_eq!(not_multipart.status, 400, "a body that is not multipart");
    st.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_real_photo_sets_the_target_and_delete_clears_it() {
    let dir = pursuit_gcs::shared::shared_data("persons/ccp/photos");
    let photos: Vec<Vec<u8>> = (1..=5)
        .map(|i| {
            let p = dir.join(format!("{i:04}.jpg"));
            std::fs::read(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
        })
        .collect();
    let st = start().await;
    let mut accepted = None;
    for photo in &photos {
        let resp = post_photo(&st, photo, "image/jpeg").await;
        if resp.status == 200 {
            accepted = Some(resp.json());
            break;
        }
        assert_eq!(resp.status, 422, "a photo GHD cannot use is a 422");
        assert_eq!(resp.json()["error"], "no_person");
    }
    let info = accepted.expect("GHD finds the person in one of the first CCP photos");
    assert_eq!(info["source"], "upload");
    assert!(info["confidence"].as_f64().is_some_and(|p| p > 0.0));
    let (w, h) = (
        info["template"]["width"].as_i64().unwrap_or(0),
        info["template"]["height"].as_i64().unwrap_or(0),
    );
    assert!(w >= 16 && h >= 16, "template {w}x{h}");
    for part in ["head", "upper_body", "lower_body", "person"] {
        let b = &info["parts"][part];
        assert_eq!(b.as_array().map(Vec::len), Some(4), "{part}: {b}");
    }
    assert_eq!(st.get_json("/api/target").await["square"], info["square"]);
    st.wait_state("the loop knows the target", |s| {
        s["loop"]["has_target"] == true
    })
    .await;

    let (n, v) = TestStation::bearer();
    let png = request(st.addr, "GET", "/api/target/template.png", &[(n, &v)], b"")
        .await
        .expect("request");
    assert_eq!(png.status, 200);
    assert_eq!(png.header("content-type"), Some("image/png"));
    let decoded = image::load_from_memory(&png.body).expect("template.png decodes");
    assert_eq!(
        (i64::from(decoded.width()), i64::from(decoded.height())),
        (w, h)
    );

    let del = st.send_json("DELETE", "/api/target", "").await;
    assert_eq!(del.status, 200);
    assert_eq!(st.get_json("/api/target").await["error"], "not_found");
    let gone = request(st.addr, "GET", "/api/target/template.png", &[(n, &v)], b"")
        .await
        .expect("request");
    assert_eq!(gone.status, 404);
    st.wait_state("the loop dropped the target", |s| {
        s["loop"]["has_target"] == false
    })
    .await;
    st.stop().await;
}
