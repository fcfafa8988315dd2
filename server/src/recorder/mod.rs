//! Recordings (gcs.md §4): annotated and raw video, the trajectory CSV and map,
//! and the blackbox that `pursuit replay` re-runs the loop from.
//!
//! The loop and the link taps hand [`Data`] to ONE recorder thread through a bounded channel:
//! when it is full the event is dropped and counted, so a slow disk never delays a PCMD. The
//! loop's toggles ([`Control`]) travel on their own unbounded channel and are never dropped.
//! A write error (e.g. a full disk) ends the recording with an alert; the flight goes on.
//! No HTTP here: the routes are `crate::app::recordings`.

pub mod blackbox;
pub mod config;
pub mod events;
pub mod fmp4;
pub mod framing;
pub mod manifest;
pub mod replay;
pub mod session;
pub mod storage;
pub mod taps;
pub mod trajectory;

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError, Sender, SyncSender, TrySendError};
use std::sync::{Arc, Mutex, PoisonError};
use std::time::{Duration, Instant};

pub use config::RecordingsConfig;
pub use events::{Control, Data, JournalRecord, TickRecord};

use manifest::{id_for, unix_ms_now};
use session::{Session, SessionSettings};

/// State shared by the handles and the thread.
#[derive(Debug, Default)]
struct Shared {
    video: AtomicBool,
    blackbox: AtomicBool,
    dropped: AtomicU64,
    running: Mutex<Option<String>>,
    alert: Mutex<Option<String>>,
}

impl Shared {
    fn running(&self) -> std::sync::MutexGuard<'_, Option<String>> {
        self.running.lock().unwrap_or_else(PoisonError::into_inner)
    }
    fn alert(&self) -> std::sync::MutexGuard<'_, Option<String>> {
        self.alert.lock().unwrap_or_else(PoisonError::into_inner)
    }
}

/// The producers' and readers' end of the recorder (cheap to clone).
#[derive(Clone)]
pub struct RecorderHandle {
    data: SyncSender<Data>,
    control: Sender<Control>,
    shared: Arc<Shared>,
    root: PathBuf,
    auto: bool,
}

impl RecorderHandle {
    /// Whether video is being recorded.
    pub fn video_on(&self) -> bool {
        self.shared.video.load(Ordering::Acquire)
    }

    /// Whether the trajectory and blackbox are being recorded.
    pub fn blackbox_on(&self) -> bool {
        self.shared.blackbox.load(Ordering::Acquire)
    }

    /// Whether every flight is recorded (`[recordings] auto`).
    pub fn auto(&self) -> bool {
        self.auto
    }

    /// Queues `data` without waiting; a full queue drops and counts it.
    pub fn offer(&self, data: Data) {
        match self.data.try_send(data) {
            Ok(()) => {}
            Err(TrySendError::Full(_)) => {
                self.shared.dropped.fetch_add(1, Ordering::Relaxed);
            }
            Err(TrySendError::Disconnected(_)) => {}
        }
    }

    /// Switches video and blackbox; `map_png` is the final map when the blackbox stops.
    pub fn set(&self, video: bool, blackbox: bool, map_png: Option<Vec<u8>>) {
        if video || blackbox {
            *self.shared.alert() = None;
        }
        self.shared.video.store(video, Ordering::Release);
        self.shared.blackbox.store(blackbox, Ordering::Release);
        let _ = self.control.send(Control::Set {
            video,
            blackbox,
            map_png,
        });
    }

    /// The id of the recording being written.
    pub fn running(&self) -> Option<String> {
        self.shared.running().clone()
    }

    /// Why the last recording stopped on its own (a write error), until the next start.
    pub fn alert(&self) -> Option<String> {
        self.shared.alert().clone()
    }

    /// Events dropped because the queue was full.
    pub fn dropped(&self) -> u64 {
        self.shared.dropped.load(Ordering::Relaxed)
    }

    /// The recordings folder.
    pub fn root(&self) -> &Path {
        &self.root
    }
}

/// The recorder thread; [`Recorder::finish`] closes every file.
pub struct Recorder {
    handle: RecorderHandle,
    thread: Option<std::thread::JoinHandle<()>>,
}

/// What the thread needs besides its channels.
struct ThreadState {
    root: PathBuf,
    cfg: RecordingsConfig,
    settings: SessionSettings,
    shared: Arc<Shared>,
    session: Option<Session>,
}

impl Recorder {
    /// Starts the thread writing under `root`; `config_json` is the effective configuration
    /// and `drone` names the drone, both for every recording.
    pub fn spawn(
        cfg: &RecordingsConfig,
        root: PathBuf,
        config_json: Vec<u8>,
        drone: String,
    ) -> std::io::Result<Recorder> {
        let (data_tx, data_rx) = mpsc::sync_channel(cfg.queue.max(1));
        let (ctl_tx, ctl_rx) = mpsc::channel();
        let shared = Arc::new(Shared::default());
        let state = ThreadState {
            root: root.clone(),
            cfg: cfg.clone(),
            settings: SessionSettings {
                drone,
                config_json,
                fragment_ms: cfg.fragment_ms,
                bitrate_bps: cfg.annotated_bitrate_bps,
            },
            shared: shared.clone(),
            session: None,
        };
        let thread = std::thread::Builder::new()
            .name("recorder".into())
            .spawn(move || state.run(&data_rx, &ctl_rx))?;
        Ok(Recorder {
            handle: RecorderHandle {
                data: data_tx,
                control: ctl_tx,
                shared,
                root,
                auto: cfg.auto,
            },
            thread: Some(thread),
        })
    }

    /// A handle for producers and readers.
    pub fn handle(&self) -> RecorderHandle {
        self.handle.clone()
    }

    /// Finishes the open recording (every file flushed, synced and closed, manifest final)
    /// and ends the thread. Blocks until done.
    pub fn finish(mut self) {
        let _ = self.handle.control.send(Control::Shutdown);
        if let Some(t) = self.thread.take() {
            if t.join().is_err() {
                tracing::error!("recorder thread panicked");
            }
        }
    }
}

impl ThreadState {
    fn run(mut self, data: &Receiver<Data>, control: &Receiver<Control>) {
        let flush_every = Duration::from_millis(self.cfg.flush_ms.max(50));
        let mut last_flush = Instant::now();
        loop {
            if !self.drain(control) {
                return self.stop(None, None);
            }
            match data.recv_timeout(Duration::from_millis(20)) {
                // A start and its first data race over the two channels (the start is sent
                // first): without a session, the pending control is applied before the data.
                Ok(d) if self.session.is_none() && !self.drain(control) => {
                    drop(d);
                    return self.stop(None, None);
                }
                Ok(d) => self.data(d),
                Err(RecvTimeoutError::Timeout) => {}
                Err(RecvTimeoutError::Disconnected) => {
                    // The producers are gone; still honour a final control message.
                    if let Ok(c) = control.recv_timeout(Duration::from_millis(50)) {
                        if self.control(c) {
                            continue;
                        }
                    }
                    return self.stop(None, None);
                }
            }
            if last_flush.elapsed() >= flush_every {
                last_flush = Instant::now();
                let dropped = self.shared.dropped.load(Ordering::Relaxed);
                if let Some(Err(e)) = self.session.as_mut().map(|s| s.flush(dropped)) {
                    self.failed(e);
                }
            }
        }
    }

    /// Applies every pending control message; false for shutdown.
    fn drain(&mut self, control: &Receiver<Control>) -> bool {
        while let Ok(c) = control.try_recv() {
            if !self.control(c) {
                return false;
            }
        }
        true
    }

    /// Applies a control message; false for shutdown.
    fn control(&mut self, c: Control) -> bool {
        match c {
            Control::Shutdown => false,
            Control::Set {
                video,
                blackbox,
                map_png,
            } => {
                if let Err(e) = self.set(video, blackbox, map_png.as_deref()) {
                    self.failed(e);
                }
                true
            }
        }
    }

    fn set(&mut self, video: bool, blackbox: bool, map: Option<&[u8]>) -> Result<(), String> {
        if !video && !blackbox {
            self.stop(map, None);
            return Ok(());
        }
        if self.session.is_none() {
            self.open()?;
        }
        if let Some(s) = self.session.as_mut() {
            s.set_video(video)?;
            s.set_blackbox(blackbox, map)?;
        }
        Ok(())
    }

    fn open(&mut self) -> Result<(), String> {
        std::fs::create_dir_all(&self.root)
            .map_err(|e| format!("recordings folder {}: {e}", self.root.display()))?;
        if let Some(max) = self.cfg.max_total_bytes() {
            storage::enforce_cap(&self.root, max, None);
        }
        let mut id = id_for(unix_ms_now());
        while self.root.join(&id).exists() {
            id.push('x');
        }
        let session = Session::open(&self.root, id.clone(), self.settings.clone())?;
        *self.shared.running() = Some(id);
        self.shared.dropped.store(0, Ordering::Relaxed);
        self.session = Some(session);
        Ok(())
    }

    fn data(&mut self, d: Data) {
        let Some(s) = self.session.as_mut() else {
            return;
        };
        if let Err(e) = s.data(d) {
            self.failed(e);
        }
    }

    /// A write failed: the recording ends with an alert (gcs.md §4), the flight goes on.
    fn failed(&mut self, e: String) {
        tracing::error!("recording stopped: {e}");
        *self.shared.alert() = Some(format!("recording stopped: {e}"));
        self.shared.video.store(false, Ordering::Release);
        self.shared.blackbox.store(false, Ordering::Release);
        self.stop(None, Some(e));
    }

    fn stop(&mut self, map: Option<&[u8]>, error: Option<String>) {
        let Some(session) = self.session.take() else {
            return;
        };
        let id = session.id().to_owned();
        let dropped = self.shared.dropped.load(Ordering::Relaxed);
        if let Err(e) = session.finish(map, dropped, error) {
            tracing::error!("recording {id} not closed cleanly: {e}");
        }
        *self.shared.running() = None;
        if let Some(max) = self.cfg.max_total_bytes() {
            storage::enforce_cap(&self.root, max, None);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn wait_for(what: &str, pred: impl Fn() -> bool) {
        for _ in 0..500 {
            if pred() {
                return;
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        panic!("never: {what}");
    }

    fn cfg() -> RecordingsConfig {
        RecordingsConfig {
            flush_ms: 50,
            ..RecordingsConfig::default()
        }
    }

    #[test]
    fn a_write_error_stops_the_recording_with_an_alert() {
        let root = tempfile::tempdir().unwrap();
        let rec = Recorder::spawn(
            &cfg(),
            root.path().to_path_buf(),
            b"{}".to_vec(),
            "sim".into(),
        )
        .unwrap();
        let h = rec.handle();
        h.set(false, true, None);
        wait_for("running", || h.running().is_some());
        let id = h.running().unwrap();
        assert!(h.blackbox_on() && h.alert().is_none());
        // The folder vanishes under the recorder (as on a failed disk): the next manifest
        // rewrite fails, the recording ends, the alert is raised.
        std::fs::remove_dir_all(root.path().join(&id)).unwrap();
        wait_for("stopped", || h.running().is_none());
        assert!(!h.blackbox_on() && !h.video_on());
        let alert = h.alert().unwrap_or_default();
        assert!(alert.starts_with("recording stopped:"), "{alert}");
        // A new start clears the alert and opens a new folder.
        h.set(false, true, None);
        wait_for("running again", || h.running().is_some());
        assert!(h.alert().is_none());
        rec.finish();
        let list = storage::list(root.path());
        assert_eq!(list.len(), 1);
        assert!(
            list[0].stopped_unix_ms.is_some(),
            "finish closes the recording"
        );
    }

    #[test]
    fn a_full_queue_drops_and_counts_instead_of_waiting() {
        let root = tempfile::tempdir().unwrap();
        let small = RecordingsConfig { queue: 1, ..cfg() };
        let rec =
            Recorder::spawn(&small, root.path().to_path_buf(), Vec::new(), "sim".into()).unwrap();
        let h = rec.handle();
        let tapped = || {
            Data::At(pursuit_drone::link::Tapped {
                at: Instant::now(),
                bytes: Arc::from(&b"AT*REF=1,0\r"[..]),
            })
        };
        for _ in 0..10_000 {
            h.offer(tapped());
        }
        assert!(h.dropped() > 0, "offer never blocks: a full queue drops");
        rec.finish();
    }
}
