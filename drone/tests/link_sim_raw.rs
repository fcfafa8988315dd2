//! The simulator against raw-socket clients (drone.md §1 to the letter):
//! bootstrap → demo, full mode, command silence, config dump, FTP, garbage.

mod link_sim_support;

use link_sim_support::raw::*;
use link_sim_support::*;
use pursuit_drone::protocol::at::AtCommand;
use tokio::io::{AsyncBufReadExt, AsyncReadExt, AsyncWriteExt, BufReader};
use tokio::net::TcpStream;

async fn reply(lines: &mut tokio::io::Lines<BufReader<tokio::net::tcp::OwnedReadHalf>>) -> String {
    lines.next_line().await.unwrap().expect("FTP reply")
}

#[tokio::test]
async fn bootstrap_then_demo_with_ack_handshake() {
    let sim = start_sim().await;
    let mut c = RawClient::new(&sim).await;
    let first = within(&sim, 5.0, c.navdata()).await;
    assert!(first.state.navdata_bootstrap() && first.options.is_empty());
    assert!(first.sequence >= 1);
    c.send(&[config("general:navdata_demo", "TRUE")]).await;
    let acked = c
        .drive_until(&sim, &[AtCommand::Comwdg], |p| p.state.command_ack())
        .await;
    assert!(acked.demo().is_some() && !acked.state.navdata_bootstrap());
    let ctrl5 = AtCommand::Ctrl {
        mode: AtCommand::CTRL_ACK,
        arg: 0,
    };
    let cleared = c
        .drive_until(&sim, &[ctrl5], |p| !p.state.command_ack())
        .await;
    assert!(cleared.state.navdata_demo());
    assert_eq!(cleared.option(0).map(|o| o.payload.len() + 4), Some(148));
    sim.shutdown().await;
}

#[tokio::test]
async fn full_mode_sends_every_block_with_increasing_sequence() {
    let sim = start_sim().await;
    let mut c = RawClient::new(&sim).await;
    c.drive_until(&sim, &[config("general:navdata_demo", "FALSE")], |p| {
        !p.state.navdata_demo() && !p.state.navdata_bootstrap()
    })
    .await;
    let mut last = 0;
    for _ in 0..50 {
        let p = within(&sim, 5.0, c.navdata()).await;
        assert_eq!(p.options.len(), 28);
        assert!(p.sequence > last);
        last = p.sequence;
    }
    sim.shutdown().await;
}

#[tokio::test]
async fn command_silence_hovers_with_lost_com_then_recovers() {
    let sim = start_sim().await;
    let mut c = RawClient::new(&sim).await;
    c.drive_until(&sim, &[config("general:navdata_demo", "TRUE")], |p| {
        p.demo().is_some()
    })
    .await;
    let pcmd = AtCommand::Pcmd {
        flag: 1,
        roll: 0.0,
        pitch: -0.3,
        gaz: 0.0,
        yaw: 0.0,
    };
    c.drive_until(&sim, &[TAKEOFF], |p| major(p) == Some(4))
        .await;
    c.drive_until(&sim, &[TAKEOFF, pcmd.clone()], |p| major(p) == Some(3))
        .await;
    // Silence: 2.5 simulated seconds without any command.
    wait_sim(&sim, 2.5).await;
    // Skip the packets queued during the silence: take one sent after it.
    let after = sim.snapshot().navdata_sequence;
    let lost = within(&sim, 2.0, async {
        loop {
            let p = c.navdata().await;
            if p.sequence > after {
                return p;
            }
        }
    })
    .await;
    let demo = lost.demo().unwrap();
    assert_eq!((demo.ctrl_state.major, demo.ctrl_state.minor), (4, 8));
    assert!(
        lost.state.communication_lost()
            && lost.state.communication_watchdog()
            && lost.state.flying()
    );
    let snap = sim.snapshot();
    assert!(snap.lost_com);
    let (vn, ve) = (snap.body.vn, snap.body.ve);
    assert!(vn.hypot(ve) < 0.3, "still moving at {vn},{ve} m/s");
    // Commands again: counter reset after the silence, control is back.
    let back = c
        .drive_until(&sim, &[TAKEOFF, pcmd], |p| major(p) == Some(3))
        .await;
    assert!(!back.state.communication_lost());
    sim.shutdown().await;
}

#[tokio::test]
async fn config_dump_on_ctrl_4_ends_with_nul() {
    let sim = start_sim().await;
    let mut c = RawClient::new(&sim).await;
    let mut control = TcpStream::connect((sim.addr(), sim.ports().control))
        .await
        .unwrap();
    c.send(&[config("control:altitude_max", "2500")]).await;
    c.send(&[AtCommand::Ctrl {
        mode: AtCommand::CTRL_GET_CONFIG,
        arg: 0,
    }])
    .await;
    let mut dump = Vec::new();
    within(&sim, 5.0, async {
        let mut buf = [0u8; 4096];
        while !dump.ends_with(&[0]) {
            let n = control.read(&mut buf).await.unwrap();
            assert!(n > 0, "control connection closed");
            dump.extend_from_slice(&buf[..n]);
        }
    })
    .await;
    let text = String::from_utf8(dump[..dump.len() - 1].to_vec()).unwrap();
    assert!(text.contains("general:num_version_soft = 2.4.8\n"));
    assert!(text.contains("control:altitude_max = 2500\n"));
    assert!(text.lines().all(|l| l.contains(" = ")));
    sim.shutdown().await;
}

#[tokio::test]
async fn ftp_serves_version_txt_with_the_busybox_pasv_reply() {
    let sim = start_sim().await;
    let stream = TcpStream::connect((sim.addr(), sim.ports().ftp))
        .await
        .unwrap();
    let (rd, mut wr) = stream.into_split();
    let mut lines = BufReader::new(rd).lines();
    assert!(reply(&mut lines).await.starts_with("220"));
    wr.write_all(b"USER anonymous\r\n").await.unwrap();
    assert!(reply(&mut lines).await.starts_with("331"));
    wr.write_all(b"PASS x\r\n").await.unwrap();
    assert!(reply(&mut lines).await.starts_with("230"));
    wr.write_all(b"PASV\r\n").await.unwrap();
    let pasv = reply(&mut lines).await;
    let inner = pasv
        .strip_prefix("227 PASV ok (")
        .and_then(|s| s.strip_suffix(')'))
        .expect(&pasv);
    let n: Vec<u16> = inner.split(',').map(|v| v.parse().unwrap()).collect();
    assert_eq!(&n[..4], &[127, 0, 0, 1]);
    let mut data = TcpStream::connect((LOOPBACK, n[4] * 256 + n[5]))
        .await
        .unwrap();
    wr.write_all(b"RETR version.txt\r\n").await.unwrap();
    assert!(reply(&mut lines).await.starts_with("150"));
    let mut body = String::new();
    data.read_to_string(&mut body).await.unwrap();
    assert_eq!(body.trim(), "2.4.8");
    assert!(reply(&mut lines).await.starts_with("226"));
    wr.write_all(b"NONSENSE\r\n").await.unwrap();
    assert!(reply(&mut lines).await.starts_with("500"));
    sim.shutdown().await;
}

#[tokio::test]
async fn garbage_on_every_port_is_counted_and_dropped() {
    let sim = start_sim().await;
    let mut c = RawClient::new(&sim).await;
    let junk: [&[u8]; 5] = [
        b"\xff\xfe\x00garbage",
        &[b'A'; 1500],
        b"AT*REF=abc,1\r",
        b"AT*PCMD=5,1,2\r",
        b"",
    ];
    for j in junk {
        c.at.send_to(j, c.sim_at).await.unwrap();
    }
    c.nav
        .send_to(&[7u8; 500], (sim.addr(), sim.ports().navdata))
        .await
        .unwrap();
    for port in [sim.ports().video, sim.ports().control, sim.ports().ftp] {
        let mut s = TcpStream::connect((sim.addr(), port)).await.unwrap();
        let _ = s.write_all(&[0xAB; 3000]).await;
        let _ = s.write_all(b"\r\nAT*REF=1,\r\n\0\0").await;
    }
    // Still a working drone afterwards.
    c.send(&[config("general:navdata_demo", "TRUE")]).await;
    c.drive_until(&sim, &[TAKEOFF], |p| major(p) == Some(4))
        .await;
    let counters = sim.snapshot().counters;
    assert!(counters.malformed_at >= 3, "{counters:?}");
    assert!(counters.bad_wakeups >= 1, "{counters:?}");
    sim.shutdown().await;
}
