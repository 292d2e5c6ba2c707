//! Tests of `notify`.

use super::*;
use std::sync::atomic::{AtomicUsize, Ordering};

/// A bound receiver standing in for systemd, with a read timeout so a failure cannot hang.
fn receiver(sock: UnixDatagram) -> UnixDatagram {
    sock.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
    sock
}

fn recv(sock: &UnixDatagram) -> String {
    let mut buf = [0u8; 4096];
    let n = sock.recv(&mut buf).unwrap();
    String::from_utf8(buf[..n].to_vec()).unwrap()
}

fn path_pair() -> (tempfile::TempDir, UnixDatagram, Notifier) {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("notify.sock");
    let rx = receiver(UnixDatagram::bind(&path).unwrap());
    let n = Notifier::from_vars(Some(path.as_os_str()), None, None).unwrap();
    (dir, rx, n)
}

fn unique_abstract_name() -> String {
    static COUNT: AtomicUsize = AtomicUsize::new(0);
    format!("dsloc-notify-test-{}-{}", std::process::id(), COUNT.fetch_add(1, Ordering::Relaxed))
}

#[test]
fn sends_the_exact_datagrams_to_a_path_socket() {
    let (_dir, rx, n) = path_pair();
    assert!(n.is_enabled());
    n.ready().unwrap();
    assert_eq!(recv(&rx), "READY=1");
    n.status("step 3: Z 700 mm, Y 0 mm, θ 30.0°").unwrap();
    assert_eq!(recv(&rx), "STATUS=step 3: Z 700 mm, Y 0 mm, θ 30.0°");
    n.watchdog().unwrap();
    assert_eq!(recv(&rx), "WATCHDOG=1");
    n.extend_timeout(Duration::from_secs(20)).unwrap();
    assert_eq!(recv(&rx), "EXTEND_TIMEOUT_USEC=20000000");
    n.stopping().unwrap();
    assert_eq!(recv(&rx), "STOPPING=1");
    n.send("READY=1\nSTATUS=up").unwrap();
    assert_eq!(recv(&rx), "READY=1\nSTATUS=up");
}

#[test]
fn status_text_loses_its_newlines() {
    let (_dir, rx, n) = path_pair();
    n.status("two\nlines\r\nand\0nul").unwrap();
    assert_eq!(recv(&rx), "STATUS=two lines  and nul");
}

#[test]
fn sends_to_an_abstract_socket() {
    let name = unique_abstract_name();
    let addr = SocketAddr::from_abstract_name(name.as_bytes()).unwrap();
    let rx = receiver(UnixDatagram::bind_addr(&addr).unwrap());
    let var = format!("@{name}");
    let n = Notifier::from_vars(Some(OsStr::new(&var)), None, None).unwrap();
    assert_eq!(n.socket(), Some(var.as_str()));
    n.ready().unwrap();
    assert_eq!(recv(&rx), "READY=1");
    n.watchdog().unwrap();
    assert_eq!(recv(&rx), "WATCHDOG=1");
    n.stopping().unwrap();
    assert_eq!(recv(&rx), "STOPPING=1");
}

#[test]
fn without_a_socket_everything_is_a_no_op() {
    for n in [Notifier::disabled(), Notifier::from_vars(None, Some("garbage"), None).unwrap()] {
        assert!(!n.is_enabled());
        assert_eq!(n.socket(), None);
        assert_eq!(n.watchdog_interval(), None);
        n.ready().unwrap();
        n.status("x").unwrap();
        n.watchdog().unwrap();
        n.stopping().unwrap();
        n.extend_timeout(Duration::from_secs(1)).unwrap();
        n.send("ANYTHING=1").unwrap();
    }
}

#[test]
fn watchdog_interval_is_half_the_timeout() {
    let (dir, _rx, _) = path_pair();
    let path = dir.path().join("notify.sock");
    let me = std::process::id().to_string();
    let n = Notifier::from_vars(Some(path.as_os_str()), Some("10000000"), Some(&me)).unwrap();
    assert_eq!(n.watchdog_interval(), Some(Duration::from_secs(5)));
    // WATCHDOG_PID unset: the watchdog is ours.
    let n = Notifier::from_vars(Some(path.as_os_str()), Some("3000"), None).unwrap();
    assert_eq!(n.watchdog_interval(), Some(Duration::from_micros(1500)));
    // No WATCHDOG_USEC: no watchdog.
    let n = Notifier::from_vars(Some(path.as_os_str()), None, Some(&me)).unwrap();
    assert_eq!(n.watchdog_interval(), None);
}

#[test]
fn a_watchdog_for_another_pid_is_ignored() {
    let other = (std::process::id() + 1).to_string();
    assert_eq!(watchdog_period(Some("10000000"), Some(&other), std::process::id()).unwrap(), None);
    assert_eq!(watchdog_period(Some("10000000"), Some("41"), 42).unwrap(), None, "another pid");
    assert_eq!(
        watchdog_period(Some("10000000"), Some("42"), 42).unwrap(),
        Some(Duration::from_secs(10))
    );
}

#[test]
fn bad_watchdog_values_are_errors_naming_the_variable() {
    for usec in ["", "0", "-5", "ten", "1.5"] {
        let e = watchdog_period(Some(usec), None, 1).unwrap_err();
        assert!(
            matches!(&e, NotifyError::BadValue { variable: "WATCHDOG_USEC", value, .. } if value == usec),
            "{usec:?}: {e}"
        );
        assert!(e.to_string().starts_with("WATCHDOG_USEC="), "{e}");
    }
    for pid in ["", "0", "abc", "-1"] {
        let e = watchdog_period(Some("1000"), Some(pid), 1).unwrap_err();
        assert!(
            matches!(&e, NotifyError::BadValue { variable: "WATCHDOG_PID", value, .. } if value == pid),
            "{pid:?}: {e}"
        );
    }
}

#[test]
fn bad_socket_values_are_errors_naming_the_socket() {
    for bad in ["", "relative/notify.sock", "vsock:2:1234"] {
        let e = Notifier::from_vars(Some(OsStr::new(bad)), None, None).unwrap_err();
        assert!(
            matches!(&e, NotifyError::BadValue { variable: "NOTIFY_SOCKET", value, .. } if value == bad),
            "{bad:?}: {e}"
        );
    }
    let long = format!("/{}", "x".repeat(200));
    let e = Notifier::from_vars(Some(OsStr::new(&long)), None, None).unwrap_err();
    assert!(matches!(&e, NotifyError::Address { socket, .. } if *socket == long), "{e}");
}

#[test]
fn sending_to_a_missing_socket_names_it() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("nobody-listens.sock");
    let n = Notifier::from_vars(Some(path.as_os_str()), None, None).unwrap();
    let e = n.ready().unwrap_err();
    let shown = e.to_string();
    assert!(
        matches!(&e, NotifyError::Send { socket, message, .. }
            if *socket == path.to_string_lossy() && message == "READY=1"),
        "{shown}"
    );
    assert!(shown.contains("nobody-listens.sock"), "{shown}");
}

#[test]
fn a_notifier_is_shared_between_threads() {
    fn assert_send_sync<T: Send + Sync>() {}
    assert_send_sync::<Notifier>();
    let (_dir, rx, n) = path_pair();
    let n = std::sync::Arc::new(n);
    let m = n.clone();
    std::thread::spawn(move || m.watchdog().unwrap()).join().unwrap();
    assert_eq!(recv(&rx), "WATCHDOG=1");
}
