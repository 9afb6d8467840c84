//! Classic P/T nets with known reachability graphs, generated for any size: dining
//! philosophers, a token ring and a mutex. Tests check the explorer's counts on them (issue
//! #18, item 6); `benches/classic.rs` measures states/s and bytes per state on them.

use crate::marking::Marking;
use crate::net::{LocalName, Net, Origin, OriginKind, PlaceId, Trigger};

/// A generated net and its initial marking.
#[derive(Clone, Debug)]
pub struct ClassicNet {
    /// The net.
    pub net: Net,
    /// Its initial marking.
    pub initial: Marking,
}

/// Builds a net from places (name, marked) and transitions (name, inputs, outputs), all
/// internal.
pub(crate) fn build(
    name: &str,
    places: &[(String, bool)],
    transitions: &[(String, Vec<usize>, Vec<usize>)],
) -> ClassicNet {
    let mut net = Net::new();
    let o = net.add_origin(Origin {
        label: name.to_owned().into(),
        kind: OriginKind::Structure,
        span: None,
        parent: None,
    });
    let ids: Vec<PlaceId> = places
        .iter()
        .map(|(p, _)| net.add_place(o, LocalName::new(p.clone())))
        .collect();
    for (t, pre, post) in transitions {
        let pre: Vec<PlaceId> = pre.iter().map(|&p| ids[p]).collect();
        let post: Vec<PlaceId> = post.iter().map(|&p| ids[p]).collect();
        net.add_transition(
            o,
            LocalName::new(t.clone()),
            Trigger::Internal,
            None,
            &pre,
            &post,
        );
    }
    let mut initial = Marking::empty(net.place_count());
    for (k, (_, marked)) in places.iter().enumerate() {
        if *marked {
            initial.insert(ids[k]);
        }
    }
    ClassicNet { net, initial }
}

/// `n` philosophers around `n` forks (`n ≥ 2`): each takes the left fork, then the right
/// one, eats and puts both back. One deadlock: everyone holds the left fork. Places per
/// philosopher: thinking, holding the left fork, eating, and the fork to the left.
pub fn philosophers(n: usize) -> ClassicNet {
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
    build(&format!("philosophers{n}"), &places, &transitions)
}

/// A ring of `n` stations passing one token (`n ≥ 1`): `n` reachable states, no deadlock.
pub fn token_ring(n: usize) -> ClassicNet {
    let places: Vec<(String, bool)> = (0..n).map(|i| (format!("has{i}"), i == 0)).collect();
    let transitions: Vec<_> = (0..n)
        .map(|i| (format!("pass{i}"), vec![i], vec![(i + 1) % n]))
        .collect();
    build(&format!("ring{n}"), &places, &transitions)
}

/// `n` independent rings of `k` stations, each passing its own token: `k^n` reachable states
/// (the interleavings a partial-order reduction avoids), no deadlock.
pub fn independent_rings(n: usize, k: usize) -> ClassicNet {
    let mut places = Vec::new();
    let mut transitions = Vec::new();
    for r in 0..n {
        for i in 0..k {
            places.push((format!("r{r}has{i}"), i == 0));
        }
        for i in 0..k {
            let (from, to) = (r * k + i, r * k + (i + 1) % k);
            transitions.push((format!("r{r}pass{i}"), vec![from], vec![to]));
        }
    }
    build(&format!("rings{n}x{k}"), &places, &transitions)
}

/// `n` processes sharing one lock: each is idle or in its critical section; `n + 1` reachable
/// states (all idle, or one of them inside), no deadlock.
pub fn mutex(n: usize) -> ClassicNet {
    let mut places = vec![("lock".to_owned(), true)];
    let mut transitions = Vec::new();
    for i in 0..n {
        places.push((format!("idle{i}"), true));
        places.push((format!("busy{i}"), false));
        let (idle, busy) = (1 + 2 * i, 2 + 2 * i);
        transitions.push((format!("enter{i}"), vec![idle, 0], vec![busy]));
        transitions.push((format!("leave{i}"), vec![busy], vec![idle, 0]));
    }
    build(&format!("mutex{n}"), &places, &transitions)
}
