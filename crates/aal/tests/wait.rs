//! The links' waits end when their time is up, however short: a wait of zero (a timer or a
//! supervision tick due right now) takes what is there and returns. iceoryx2's timed wait
//! with a timeout below a microsecond blocked until the next wake-up, which may never come:
//! an executive hung that way in CI with nothing to wake it.

use std::sync::mpsc;
use std::time::Duration;

use aal::{ArchitectureLink, ExecutiveLink};

/// Runs `f` on a thread and says whether it returned within a minute (a hang, not a
/// timing: a wait of zero returns at once).
fn returns(f: impl FnOnce() + Send + 'static) -> bool {
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        f();
        let _ = tx.send(());
    });
    rx.recv_timeout(Duration::from_secs(60)).is_ok()
}

#[test]
fn an_executive_wait_of_zero_or_of_less_than_a_microsecond_returns() {
    let domain = blackboard::Domain::isolated("aalwait0");
    let node = domain.node("mcs").expect("node");
    assert!(returns(move || {
        let mut link =
            ExecutiveLink::new(node, &["vehicle"], Some(Duration::from_secs(60))).expect("link");
        let mut out = Vec::new();
        for t in [Duration::ZERO, Duration::from_nanos(500)] {
            link.wait(t, &mut out).expect("wait");
        }
        assert!(out.is_empty(), "{out:?}");
    }));
}

#[test]
fn an_architecture_wait_of_zero_or_of_less_than_a_microsecond_returns() {
    let domain = blackboard::Domain::isolated("aalwait1");
    let node = domain.node("vehicle").expect("node");
    assert!(returns(move || {
        let link = ArchitectureLink::connect(node, "vehicle", &["Goto"]).expect("link");
        for t in [Duration::ZERO, Duration::from_nanos(500)] {
            assert!(!link.wait(t).expect("wait"), "no action came");
        }
    }));
}
