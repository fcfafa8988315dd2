//! `/video.mjpeg` and `/api/snapshot.jpg` end to end (issue 3): frames rendered
//! by the real simulator, H.264 over the wire, decoded by the link, annotated
//! and JPEG-encoded by the station.

use pursuit_gcs::http::{request, stream};
use pursuit_gcs::station::{start, TestStation};

fn decode(jpeg: &[u8]) -> image::RgbImage {
    image::load_from_memory_with_format(jpeg, image::ImageFormat::Jpeg)
        .expect("a valid JPEG")
        .to_rgb8()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn mjpeg_delivers_annotated_640x360_frames() {
    let st = start().await;
    let (n, v) = TestStation::bearer();
    let mut video = stream(st.addr, "/video.mjpeg", &[(n, &v)]).await.unwrap();
    assert_eq!(video.head.status, 200);
    assert_eq!(
        video.head.header("content-type"),
        Some("multipart/x-mixed-replace; boundary=pursuitframe")
    );

    let mut frames = Vec::new();
    for _ in 0..4 {
        let (headers, jpeg) = video.next_part("pursuitframe").await.unwrap();
        assert!(
            headers.contains(&("content-type".into(), "image/jpeg".into())),
            "{headers:?}"
        );
        let img = decode(&jpeg);
        assert_eq!(img.dimensions(), (640, 360));
        frames.push(img);
    }
    assert_ne!(
        frames[0].as_raw(),
        frames[3].as_raw(),
        "the parts are successive frames, not one repeated"
    );

    // The HUD strip at the top is darkened text on the scene: it has both dark
    // pixels (the strip) and bright ones (the letters).
    let strip: Vec<u8> = (0..20)
        .flat_map(|y| (0..400).map(move |x| (x, y)))
        .map(|(x, y)| frames[3].get_pixel(x, y)[1])
        .collect();
    assert!(
        strip.iter().any(|&g| g > 180)
            && strip.iter().filter(|&&g| g < 100).count() > strip.len() / 2
    );

    let snap = request(st.addr, "GET", "/api/snapshot.jpg", &[(n, &v)], b"")
        .await
        .unwrap();
    assert_eq!(snap.status, 200);
    assert_eq!(snap.header("content-type"), Some("image/jpeg"));
    assert_eq!(decode(&snap.body).dimensions(), (640, 360));
    drop(video);
    st.stop().await;
}
