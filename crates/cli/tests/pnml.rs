//! `rauvi-cli verify NET.pnml` on classic nets generated here, against counts derived here
//! by a plain breadth-first search of the same model (issue #18, items 4 and 6): dining
//! philosophers (one deadlock, every philosopher holding the left fork), a mutex, a net that
//! is not 1-safe, and a file that is not PNML. The nets and their counts are written here on
//! purpose, not taken from `petri::classic`, `petri::export` and the reference search: the
//! importer then reads documents our exporter did not write, checked by a search that is not
//! ours.

use std::collections::{HashSet, VecDeque};
use std::path::PathBuf;
use std::process::{Command, Output};

/// A P/T net: places with their initial marking, transitions with their pre- and post-sets.
struct PtNet {
    places: Vec<(String, bool)>,
    transitions: Vec<(String, Vec<usize>, Vec<usize>)>,
}

impl PtNet {
    fn pnml(&self) -> String {
        let mut s = String::from(
            "<?xml version=\"1.0\"?>\n<pnml xmlns=\"http://www.pnml.org/version-2009/grammar/pnml\">\n\
             <net id=\"n\" type=\"http://www.pnml.org/version-2009/grammar/ptnet\"><page id=\"pg\">\n",
        );
        for (p, marked) in &self.places {
            let m = if *marked {
                "<initialMarking><text>1</text></initialMarking>"
            } else {
                ""
            };
            s += &format!("<place id=\"{p}\">{m}</place>\n");
        }
        let mut arc = 0;
        for (t, pre, post) in &self.transitions {
            s += &format!("<transition id=\"{t}\"/>\n");
            for &p in pre {
                arc += 1;
                s += &format!(
                    "<arc id=\"a{arc}\" source=\"{}\" target=\"{t}\"/>\n",
                    self.places[p].0
                );
            }
            for &p in post {
                arc += 1;
                s += &format!(
                    "<arc id=\"a{arc}\" source=\"{t}\" target=\"{}\"/>\n",
                    self.places[p].0
                );
            }
        }
        s + "</page></net></pnml>\n"
    }

    /// States, dead states, the length of a shortest path to a dead state, whether a firing
    /// put a second token on a place: by breadth-first search on token sets.
    fn search(&self) -> (usize, usize, Option<usize>, bool) {
        let start: Vec<bool> = self.places.iter().map(|p| p.1).collect();
        let mut seen = HashSet::from([start.clone()]);
        let mut queue = VecDeque::from([(start, 0usize)]);
        let (mut dead, mut shortest, mut unsafe_) = (0, None, false);
        while let Some((m, depth)) = queue.pop_front() {
            let mut enabled = false;
            for (_, pre, post) in &self.transitions {
                if !pre.iter().all(|&p| m[p]) {
                    continue;
                }
                enabled = true;
                let mut next = m.clone();
                for &p in pre {
                    next[p] = false;
                }
                for &p in post {
                    unsafe_ |= next[p];
                    next[p] = true;
                }
                if seen.insert(next.clone()) {
                    queue.push_back((next, depth + 1));
                }
            }
            if !enabled {
                dead += 1;
                shortest.get_or_insert(depth);
            }
        }
        (seen.len(), dead, shortest, unsafe_)
    }
}

/// `n` philosophers around `n` forks; each takes the left fork, then the right one, eats and
/// puts both back.
fn philosophers(n: usize) -> PtNet {
    let mut places = Vec::new();
    for i in 0..n {
        places.push((format!("think{i}"), true));
        places.push((format!("left{i}"), false));
        places.push((format!("eat{i}"), false));
        places.push((format!("fork{i}"), true));
    }
    let (think, left, eat, fork) = (|i| 4 * i, |i| 4 * i + 1, |i| 4 * i + 2, |i| 4 * i + 3);
    let mut transitions = Vec::new();
    for i in 0..n {
        let right = (i + 1) % n;
        transitions.push((
            format!("take_left{i}"),
            vec![think(i), fork(i)],
            vec![left(i)],
        ));
        transitions.push((
            format!("take_right{i}"),
            vec![left(i), fork(right)],
            vec![eat(i)],
        ));
        transitions.push((
            format!("release{i}"),
            vec![eat(i)],
            vec![think(i), fork(i), fork(right)],
        ));
    }
    PtNet {
        places,
        transitions,
    }
}

/// `rauvi-cli verify NET.pnml --json`, with partial-order reduction (the default) or
/// without (`full`).
fn verify(net: &PtNet, tag: &str, full: bool) -> (Output, serde_json::Value) {
    let path: PathBuf =
        std::env::temp_dir().join(format!("rauvi-{tag}-{full}-{}.pnml", std::process::id()));
    std::fs::write(&path, net.pnml()).expect("write");
    let out = Command::new(env!("CARGO_BIN_EXE_rauvi-cli"))
        .args(["verify", path.to_str().expect("utf-8"), "--json"])
        .args(full.then_some("--no-reduction"))
        .output()
        .expect("runs");
    let _ = std::fs::remove_file(&path);
    let v = serde_json::from_slice(&out.stdout).unwrap_or(serde_json::Value::Null);
    (out, v)
}

#[test]
fn dining_philosophers_have_the_counts_of_a_plain_search_and_one_deadlock() {
    for n in [2, 3, 5, 7] {
        let net = philosophers(n);
        let (states, dead, shortest, unsafe_) = net.search();
        assert_eq!(
            (dead, shortest, unsafe_),
            (1, Some(n), false),
            "the model, n = {n}"
        );
        // In full, the plain search's count; reduced, no more, and the same answers.
        for full in [true, false] {
            let (out, v) = verify(&net, "phil", full);
            assert_eq!(out.status.code(), Some(1), "a deadlock fails: {v}");
            assert_eq!(v["reduced"], !full);
            // In full, the compact search: a philosopher's states are one component.
            assert_eq!(v["key_bits"].is_u64(), full, "{v}");
            assert_eq!(v["bytes_per_state"].is_f64(), full, "{v}");
            let explored = v["states"].as_u64().expect("states") as usize;
            match full {
                true => assert_eq!(explored, states, "n = {n}: {v}"),
                false => assert!(explored <= states, "n = {n}: {v}"),
            }
            assert_eq!(v["deadlocks"], 1);
            assert_eq!(v["safe"], true);
            assert_eq!(v["truncated"], false);
            let witness = v["deadlock_witness"].as_array().expect("a witness");
            assert_eq!(witness.len(), n, "{v}");
            assert!(
                witness
                    .iter()
                    .all(|t| t.as_str().is_some_and(|t| t.starts_with("take_left")))
            );
            assert_eq!(v["dead_transitions"].as_array().map(Vec::len), Some(0));
        }
    }
}

#[test]
fn a_mutex_is_deadlock_free_and_a_second_token_is_reported() {
    let mutex = PtNet {
        places: ["idle1", "busy1", "lock", "idle2", "busy2"]
            .iter()
            .map(|p| (p.to_string(), p.starts_with("idle") || *p == "lock"))
            .collect(),
        transitions: vec![
            ("enter1".into(), vec![0, 2], vec![1]),
            ("leave1".into(), vec![1], vec![0, 2]),
            ("enter2".into(), vec![3, 2], vec![4]),
            ("leave2".into(), vec![4], vec![3, 2]),
            // Both inside at once: never enabled.
            ("both".into(), vec![1, 4], vec![1, 4]),
        ],
    };
    let (states, dead, _, _) = mutex.search();
    for full in [true, false] {
        let (out, v) = verify(&mutex, "mutex", full);
        assert_eq!(out.status.code(), Some(0), "{v}");
        assert_eq!(
            (v["states"].as_u64(), v["deadlocks"].as_u64()),
            (Some(states as u64), Some(dead as u64))
        );
        assert_eq!(v["dead_transitions"], serde_json::json!(["both"]), "{v}");
    }
    // `t` marks b; then `u` moves a's token to b as well.
    let unsafe_net = PtNet {
        places: vec![("p".into(), true), ("a".into(), false), ("b".into(), false)],
        transitions: vec![
            ("t".into(), vec![0], vec![1, 2]),
            ("u".into(), vec![1], vec![2]),
        ],
    };
    assert!(unsafe_net.search().3);
    for full in [true, false] {
        let (out, v) = verify(&unsafe_net, "unsafe", full);
        assert_eq!(out.status.code(), Some(1), "{v}");
        assert_eq!(v["safe"], false);
        assert_eq!(v["unsafe_witness"]["place"], "b");
        assert_eq!(v["unsafe_witness"]["trace"], serde_json::json!(["t", "u"]));
    }
}

/// A net whose markings need more than the compact search's 128 bits is explored in full by
/// the bitset explorer, with the same answers: a chain `p0 → p1 → …` that leaves a token
/// on `q_i` at each step (each `q_i` can join only the chain's own component, which one of
/// them takes: 129 single places).
#[test]
fn a_net_too_wide_for_the_compact_keys_is_explored_by_the_bitset_search() {
    let n = 130;
    let mut places: Vec<(String, bool)> = (0..=n).map(|i| (format!("p{i}"), i == 0)).collect();
    places.extend((0..n).map(|i| (format!("q{i}"), false)));
    let transitions = (0..n)
        .map(|i| (format!("t{i}"), vec![i], vec![i + 1, n + 1 + i]))
        .collect();
    let chain = PtNet {
        places,
        transitions,
    };
    let (out, v) = verify(&chain, "wide", true);
    assert_eq!(out.status.code(), Some(1), "the end is a deadlock: {v}");
    assert_eq!(v["key_bits"], serde_json::Value::Null, "{v}");
    assert_eq!(v["states"], n as u64 + 1);
    assert_eq!(v["deadlocks"], 1);
    assert_eq!(
        v["deadlock_witness"].as_array().map(Vec::len),
        Some(n),
        "{v}"
    );
}

/// What a 1-safe net cannot hold is reported, not refused: an arc of weight 2 out of a
/// transition breaks 1-safety when it fires (with its trace), one into a transition makes it
/// dead, and two tokens in the initial marking make the net unsafe from the start.
#[test]
fn weights_and_markings_above_one_are_reported_as_not_one_safe() {
    // `go` puts two tokens on `b` (two arcs); `both` needs two tokens on `a`.
    let heavy = PtNet {
        places: vec![("p".into(), true), ("a".into(), true), ("b".into(), false)],
        transitions: vec![
            ("go".into(), vec![0], vec![2, 2]),
            ("both".into(), vec![1, 1], vec![0]),
        ],
    };
    for full in [true, false] {
        let (out, v) = verify(&heavy, "heavy", full);
        assert_eq!(out.status.code(), Some(1), "{v}");
        assert_eq!(v["safe"], false, "{v}");
        assert_eq!(
            v["unsafe_witness"]["trace"],
            serde_json::json!(["go"]),
            "{v}"
        );
        assert!(
            v["unsafe_witness"]["place"]
                .as_str()
                .is_some_and(|p| p.starts_with("b (puts 2 tokens")),
            "{v}"
        );
        assert_eq!(v["dead_transitions"], serde_json::json!(["both"]), "{v}");
        assert_eq!(v["initially_marked"], 2, "{v}");
        assert_eq!(
            v["beyond_one_safe"].as_array().map(Vec::len),
            Some(2),
            "{v}"
        );
    }
    let doc = |tokens: u32| {
        format!(
            "<pnml><net id=\"n\" type=\"http://www.pnml.org/version-2009/grammar/ptnet\"><page id=\"g\">\
             <place id=\"p\"><initialMarking><text>{tokens}</text></initialMarking></place>\
             <place id=\"q\"/><transition id=\"t\"/>\
             <arc id=\"a\" source=\"p\" target=\"t\"/><arc id=\"b\" source=\"t\" target=\"q\"/>\
             </page></net></pnml>"
        )
    };
    let path = std::env::temp_dir().join(format!("rauvi-two-{}.pnml", std::process::id()));
    for (tokens, code) in [(2, 1), (1, 1)] {
        std::fs::write(&path, doc(tokens)).expect("write");
        let out = Command::new(env!("CARGO_BIN_EXE_rauvi-cli"))
            .args(["verify", path.to_str().expect("utf-8"), "--json"])
            .output()
            .expect("runs");
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("json");
        // One token: t fires once and the net is dead (a deadlock, exit 1, but 1-safe).
        assert_eq!(out.status.code(), Some(code), "{v}");
        assert_eq!(v["safe"], tokens == 1, "{v}");
        if tokens == 2 {
            assert_eq!(v["explored"], false);
            assert_eq!(v["unsafe_witness"]["tokens"], 2);
            assert_eq!(v["unsafe_witness"]["place"], "p");
        }
    }
    let _ = std::fs::remove_file(&path);
}

#[test]
fn a_file_that_is_not_pnml_is_bad_input_with_why() {
    let path = std::env::temp_dir().join(format!("rauvi-garbage-{}.pnml", std::process::id()));
    std::fs::write(&path, "not a net").expect("write");
    let out = Command::new(env!("CARGO_BIN_EXE_rauvi-cli"))
        .args(["verify", path.to_str().expect("utf-8")])
        .output()
        .expect("runs");
    let _ = std::fs::remove_file(&path);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("not a PNML document"), "{err}");
}
