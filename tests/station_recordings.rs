//! Recordings end to end (gcs.md §4): a simulated flight recorded with `RECV` and
//! `RECB` through `POST /api/command` on a real station (simulator over the real wire), then
//! the files checked with ffprobe and the blackbox reader, the `/api/recordings` routes
//! (list, manifest, Range downloads, traversal attempts, 409 for the running recording),
//! and a standby mission with a target replayed offline through the same loop code.
//! Counts and order only; timeouts are guards.

use std::path::{Path, PathBuf};
use std::process::Command;

use pursuit_gcs::http::{multipart, request, upload};
use pursuit_gcs::station::{start, start_with, TestStation};
use pursuit_server::recorder::blackbox::Kind;
use pursuit_server::recorder::events::TickRecord;
use pursuit_server::recorder::replay;
use serde_json::Value;

async fn get(st: &TestStation, path: &str, extra: &[(&str, &str)]) -> pursuit_gcs::http::Response {
    let (n, v) = TestStation::bearer();
    let mut headers = vec![(n, v.as_str())];
    headers.extend_from_slice(extra);
    request(st.addr, "GET", path, &headers, b"")
        .await
        .expect("request")
}

/// Frames ffprobe decodes in the first video stream of `file`.
fn ffprobe_frames(file: &Path) -> u64 {
    let out = Command::new("ffprobe")
        .args(["-v", "error", "-count_frames", "-select_streams", "v:0"])
        .args([
            "-show_entries",
            "stream=nb_read_frames,codec_name",
            "-of",
            "json",
        ])
        .arg(file)
        .output()
        .expect("ffprobe missing: run `make deps` (Debian ffmpeg)");
    assert!(
        out.status.success(),
        "ffprobe {}: {}",
        file.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    let v: Value = serde_json::from_slice(&out.stdout).expect("ffprobe JSON");
    assert_eq!(v["streams"][0]["codec_name"], "h264", "{v}");
    v["streams"][0]["nb_read_frames"]
        .as_str()
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("no frame count: {v}"))
}

fn within_5pct(got: u64, want: u64, what: &str) {
    let tol = (want as f64 * 0.05).max(1.0);
    assert!(
        (got as f64 - want as f64).abs() <= tol,
        "{what}: {got} frames, expected {want} ±5 %"
    );
}

/// Waits until the recording `id` has a final manifest.
async fn stopped(st: &TestStation, id: &str) -> Value {
    st.wait_state("recording flags off", |s| {
        s["recording"]["video"] == false && s["recording"]["trajectory"] == false
    })
    .await;
    for _ in 0..400 {
        let m = st.get_json(&format!("/api/recordings/{id}")).await;
        if !m["stopped_unix_ms"].is_null() {
            return m;
        }
        tokio::time::sleep(std::time::Duration::from_millis(50)).await;
    }
    panic!("recording {id} never stopped");
}

async fn running_id(st: &TestStation) -> String {
    st.wait_state("both recordings on", |s| {
        s["recording"]["video"] == true && s["recording"]["trajectory"] == true
    })
    .await;
    for _ in 0..400 {
        let list = st.get_json("/api/recordings").await;
        if let Some(id) = list["running"].as_str() {
            return id.to_owned();
        }
        tokio::time::sleep(std::time::Duration::from_millis(50)).await;
    }
    panic!("no running recording listed");
}

/// The decision records of a blackbox.
fn decisions(dir: &Path) -> (Vec<TickRecord>, u64) {
    let (records, truncated) = replay::read_blackbox(dir).expect("blackbox reads");
    assert!(!truncated, "a cleanly stopped blackbox ends on a record");
    let ticks = records
        .iter()
        .filter(|r| r.kind == Kind::Decision as u8)
        .map(|r| serde_json::from_slice(&r.payload).expect("decision JSON"))
        .collect();
    // The raw video starts on the first IDR.
    let video = records
        .iter()
        .filter(|r| r.kind == Kind::Video as u8)
        .filter_map(pursuit_server::recorder::blackbox::split_video)
        .skip_while(|(h, _)| !h.is_idr())
        .count() as u64;
    (ticks, video)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_recorded_flight_has_playable_video_a_row_per_tick_and_safe_downloads() {
    let st = start().await;
    st.wait_state("landed with frames", |s| {
        s["state"] == "landed" && s["loop"]["frames"].as_u64() > Some(5)
    })
    .await;
    st.command("RECV").await;
    st.command("RECB").await;
    let id = running_id(&st).await;
    let r = st.send_json("POST", "/api/flight/takeoff", "{}").await;
    assert_eq!(r.status, 202, "{}", String::from_utf8_lossy(&r.body));
    let f0 = st.get_json("/api/state").await["loop"]["frames"]
        .as_u64()
        .expect("frames");
    st.wait_state("120 more frames", |s| {
        s["loop"]["frames"].as_u64() > Some(f0 + 120)
    })
    .await;

    // The running recording cannot be deleted.
    let del = st
        .send_json("DELETE", &format!("/api/recordings/{id}"), "")
        .await;
    assert_eq!(del.status, 409, "{}", String::from_utf8_lossy(&del.body));

    st.command("RECV").await;
    st.command("RECB").await;
    let manifest = stopped(&st, &id).await;
    let dir: PathBuf = st.data_dir().join("recordings").join(&id);
    let names: Vec<&str> = manifest["files"]
        .as_array()
        .expect("files")
        .iter()
        .filter_map(|f| f["name"].as_str())
        .collect();
    for want in [
        "video.mp4",
        "video_raw.mp4",
        "trajectory.csv",
        "blackbox.bin",
        "map.png",
        "config.json",
    ] {
        assert!(names.contains(&want), "{want} missing from {names:?}");
    }
    assert_eq!(manifest["dropped"], 0, "{manifest}");

    // One CSV row per loop tick: as many rows as decisions in the blackbox and ticks in the
    // manifest, and the ticks are consecutive loop ticks.
    let csv = std::fs::read_to_string(dir.join("trajectory.csv")).expect("csv");
    let mut lines = csv.lines();
    assert_eq!(
        lines.next(),
        Some("t,x,y,z,yaw,vx,vy,vz,battery,mode,target_x,target_y,box_x,box_y,box_w,box_h")
    );
    let rows = lines.count() as u64;
    let (ticks, pave_frames) = decisions(&dir);
    assert_eq!(rows, ticks.len() as u64);
    assert_eq!(manifest["ticks"].as_u64(), Some(rows));
    assert!(rows >= 120, "{rows} rows");
    for pair in ticks.windows(2) {
        assert_eq!(pair[1].tick, pair[0].tick + 1, "no tick missing");
    }
    let frame_ticks = ticks.iter().filter(|t| t.frame.is_some()).count() as u64;

    // The videos play: ffprobe decodes as many frames as were recorded (±5 %).
    let annotated = ffprobe_frames(&dir.join("video.mp4"));
    within_5pct(annotated, frame_ticks, "annotated video vs frame ticks");
    within_5pct(
        annotated,
        manifest["video_frames"].as_u64().expect("video_frames"),
        "annotated video vs manifest",
    );
    let raw = ffprobe_frames(&dir.join("video_raw.mp4"));
    within_5pct(raw, pave_frames, "raw video vs PaVE frames");

    // Range requests answer 206 with exactly those bytes.
    let bytes = std::fs::read(dir.join("video.mp4")).expect("mp4");
    let path = format!("/api/recordings/{id}/video.mp4");
    let part = get(&st, &path, &[("Range", "bytes=100-1099")]).await;
    assert_eq!(part.status, 206);
    assert_eq!(part.body, bytes[100..1100]);
    assert_eq!(
        part.header("content-range"),
        Some(format!("bytes 100-1099/{}", bytes.len()).as_str())
    );
    let whole = get(&st, &path, &[]).await;
    assert_eq!((whole.status, whole.body.len()), (200, bytes.len()));

    // The list shows it with its manifest data.
    let list = st.get_json("/api/recordings").await;
    let listed = list["recordings"].as_array().expect("list");
    assert!(listed
        .iter()
        .any(|m| m["id"] == id.as_str() && m["ticks"].as_u64() == Some(rows)));
    assert!(list["running"].is_null());

    // Traversal and bad names never reach the disk.
    for bad in [
        format!("/api/recordings/{id}/..%2Fmanifest.json"),
        format!("/api/recordings/{id}/.hidden"),
        format!("/api/recordings/{id}/a..b"),
        "/api/recordings/..".to_owned(),
        "/api/recordings/..%2F..%2Fetc".to_owned(),
        "/api/recordings/%2E%2E/manifest.json".to_owned(),
        "/api/recordings/a.b".to_owned(),
    ] {
        let r = get(&st, &bad, &[]).await;
        assert!(
            matches!(r.status, 400 | 404),
            "{bad}: {} {}",
            r.status,
            String::from_utf8_lossy(&r.body)
        );
    }
    let missing = get(&st, "/api/recordings/nope", &[]).await;
    assert_eq!(missing.status, 404);
    let no_file = get(&st, &format!("/api/recordings/{id}/nope.mp4"), &[]).await;
    assert_eq!(no_file.status, 404);
    let unauth = request(st.addr, "GET", "/api/recordings", &[], b"")
        .await
        .expect("req");
    assert_eq!(unauth.status, 401);

    // A finished recording is deleted.
    let del = st
        .send_json("DELETE", &format!("/api/recordings/{id}"), "")
        .await;
    assert_eq!(del.status, 204, "{}", String::from_utf8_lossy(&del.body));
    assert!(!dir.exists());
    st.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn auto_records_every_flight_from_take_off_to_landing() {
    let st = start_with(|cfg| cfg.recordings.auto = true).await;
    st.wait_state("landed with frames", |s| {
        s["state"] == "landed" && s["loop"]["frames"].as_u64() > Some(5)
    })
    .await;
    assert!(
        st.get_json("/api/recordings").await["recordings"]
            .as_array()
            .is_some_and(|l| l.is_empty()),
        "nothing is recorded on the ground"
    );
    let r = st.send_json("POST", "/api/flight/takeoff", "{}").await;
    assert_eq!(r.status, 202, "{}", String::from_utf8_lossy(&r.body));
    let id = running_id(&st).await;
    st.wait_state("flying", |s| {
        s["state"] == "hovering" || s["state"] == "flying"
    })
    .await;
    let r = st.send_json("POST", "/api/flight/land", "{}").await;
    assert_eq!(r.status, 202, "{}", String::from_utf8_lossy(&r.body));
    st.wait_state("landed again", |s| s["state"] == "landed")
        .await;
    let manifest = stopped(&st, &id).await;
    assert!(manifest["ticks"].as_u64() > Some(0), "{manifest}");
    assert!(manifest["video_frames"].as_u64() > Some(0), "{manifest}");
    // Landed again: the next take-off starts a second recording, the first one stays.
    let r = st.send_json("POST", "/api/flight/takeoff", "{}").await;
    assert_eq!(r.status, 202, "{}", String::from_utf8_lossy(&r.body));
    let second = running_id(&st).await;
    assert_ne!(second, id);
    let list = st.get_json("/api/recordings").await;
    assert_eq!(
        list["recordings"].as_array().map(Vec::len),
        Some(2),
        "{list}"
    );
    st.stop().await;
}

fn shared() -> PathBuf {
    std::env::var_os("PURSUIT_SHARED")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared")))
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_recorded_standby_mission_replays_to_the_same_orders_and_boxes() {
    let persons = shared().join("data/persons/ccp");
    let photo_path = persons.join("photos/0024.jpg");
    let photo = std::fs::read(&photo_path).unwrap_or_else(|e| {
        panic!(
            "{}: {e}; set PURSUIT_SHARED to the shared data folder (make data)",
            photo_path.display()
        )
    });
    let scenario = PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/drone/scenarios/standby.toml"
    ));
    let st = start_with(|cfg| {
        cfg.sim.scenario = Some(scenario);
        cfg.sim.persons_dir = Some(persons.clone());
        cfg.sim.time_scale = 0.3;
    })
    .await;
    st.wait_state("landed", |s| s["state"] == "landed").await;
    // One message that starts the blackbox and arms standby: the arming, in the same batch
    // as the start, must be in the blackbox too, or the replayed pilot never arms.
    st.command("RECB AUTO1").await;
    st.wait_state("blackbox on", |s| s["recording"]["trajectory"] == true)
        .await;
    let id = st.get_json("/api/recordings").await["running"]
        .as_str()
        .expect("running")
        .to_owned();
    let (n, v) = TestStation::bearer();
    let (ctype, body) = multipart("photo", "0024.jpg", "image/jpeg", &photo);
    let headers = [(n, v.as_str()), ("Content-Type", ctype.as_str())];
    let up = upload(st.addr, "POST", "/api/target", &headers, &body)
        .await
        .expect("upload");
    assert_eq!(up.status, 200, "{}", String::from_utf8_lossy(&up.body));
    let f0 = st.get_json("/api/state").await["loop"]["frames"]
        .as_u64()
        .expect("frames");
    st.wait_state("the target tracked for a while", |s| {
        s["loop"]["frames"].as_u64() > Some(f0 + 150) && s["target"]["found"] == true
    })
    .await;
    st.command("RECB").await;
    let manifest = stopped(&st, &id).await;
    assert_eq!(manifest["dropped"], 0, "{manifest}");
    // The station's data dir goes with the station: keep a copy of the recording.
    let keep = tempfile::tempdir().expect("temp dir");
    let from = st.data_dir().join("recordings").join(&id);
    for entry in std::fs::read_dir(&from).expect("recording folder") {
        let entry = entry.expect("entry");
        std::fs::copy(entry.path(), keep.path().join(entry.file_name())).expect("copy");
    }
    st.stop().await;
    let dir = keep.path().to_path_buf();

    let (ticks, _) = decisions(&dir);
    assert!(
        ticks.iter().any(|t| t.tracked.is_some_and(|b| b.found)),
        "the recording tracked the target"
    );
    let report = tokio::task::spawn_blocking(move || replay::replay(&dir, |_| {}, |_, _| {}))
        .await
        .expect("replay thread")
        .expect("replay runs");
    eprintln!("{}", serde_json::to_string_pretty(&report).expect("json"));
    assert_eq!(
        report.frames + report.idle_ticks + report.frames_missing,
        ticks.len() as u64
    );
    // The recorder hands over the GOP in progress at the start: every ticked frame decodes.
    assert_eq!(report.frames_missing, 0, "{report:?}");
    assert!(report.orders_equal_share >= 0.99, "{report:?}");
    assert!(report.box_iou_mean >= 0.99, "{report:?}");
    assert!(report.boxes_compared > 0);
}
