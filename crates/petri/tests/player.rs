//! The player: deterministic, replayable, drops stale events, aborts through the mission's
//! structure, runs executive timers, pauses; and every marking it reaches is one the verifier
//! explored (the same semantics).

mod common;

use std::borrow::Cow;
use std::collections::HashSet;

use mission::{Arg, Command, Input, TaskId, TaskOutcome, Verb};
use petri::Trigger;
use petri::explore::{ExploreOptions, explore};
use petri::player::{Outcome, Player, TraceEntry};
use petri::shapes::generated_mission;
use petri::{CertifiedNet, NetBuilder, PrimitiveKind, Source};

/// A deterministic environment: answers enabled tasks with `ok` or `fail` chosen by a
/// linear congruential generator.
struct Env {
    state: u64,
}

impl Env {
    fn next(&mut self) -> u64 {
        self.state = self
            .state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        self.state >> 33
    }
    /// Picks an event some waiting transition accepts (or, one time in eight, a stale one).
    fn pick(&mut self, net: &CertifiedNet, p: &Player) -> Option<Input> {
        let waiting: Vec<(TaskId, Cow<'static, str>)> = net
            .net()
            .transitions()
            .filter(|(t, _)| p.marking().enables(net.net(), *t))
            .filter_map(|(_, tr)| match &tr.trigger {
                Trigger::Event { task, event } => Some((*task, event.clone())),
                Trigger::Internal => None,
            })
            .collect();
        if waiting.is_empty() {
            return None;
        }
        if self.next().is_multiple_of(8) {
            return Some(Input::Event {
                task: TaskId(0),
                event: Cow::Borrowed("no-such-event"),
            });
        }
        let (task, event) = waiting[self.next() as usize % waiting.len()].clone();
        Some(Input::Event { task, event })
    }
}

fn run(
    net: &CertifiedNet,
    seed: u64,
    steps: usize,
) -> (Vec<TraceEntry>, Vec<(u64, Input)>, Option<Outcome>) {
    let mut p = Player::new(net).expect("player");
    let mut env = Env { state: seed };
    p.start(0).expect("start");
    let mut inputs = Vec::new();
    for k in 0..steps {
        if p.finished().is_some() {
            break;
        }
        let Some(i) = env.pick(net, &p) else { break };
        let now = (k as u64 + 1) * 1_000_000;
        inputs.push((now, i.clone()));
        p.input(now, i).expect("input");
    }
    (p.trace().to_vec(), inputs, p.finished())
}

#[test]
fn same_inputs_same_trace_and_replay_reproduces_it() {
    let net = generated_mission(40).expect("builds");
    for seed in 1..20 {
        let (trace, inputs, _) = run(&net, seed, 400);
        let (again, _, _) = run(&net, seed, 400);
        assert_eq!(trace, again, "deterministic for seed {seed}");
        // Replaying only the recorded inputs reproduces the whole trace.
        let mut p = Player::new(&net).expect("player");
        p.start(0).expect("start");
        for (t, i) in inputs {
            p.input(t, i).expect("input");
        }
        assert_eq!(p.trace(), &trace[..], "replay for seed {seed}");
    }
}

#[test]
fn stale_events_are_dropped_and_change_nothing() {
    let net = generated_mission(13).expect("builds");
    let mut p = Player::new(&net).expect("player");
    p.start(0).expect("start");
    let before = p.marking().clone();
    let acts = p
        .input(
            5,
            Input::Event {
                // SearchObject: an action, not begun before Goto and Lights.
                task: TaskId(4),
                event: Cow::Borrowed("ok"),
            },
        )
        .expect("input");
    assert!(acts.is_empty());
    assert_eq!(p.marking(), &before);
    assert_eq!(p.stats().dropped, 1);
    assert!(matches!(p.trace().last(), Some(TraceEntry::Dropped { .. })));
}

#[test]
fn events_no_transition_takes_are_reported_as_unexpected() {
    // A misspelt outcome, `ok` from a behaviour (which only ever fails), a task that is not
    // in the mission: none changes the marking, each is recorded and counted apart from the
    // stale events, so the run reports it instead of hanging silently.
    let net = generated_mission(13).expect("builds");
    let mut p = Player::new(&net).expect("player");
    p.start(0).expect("start");
    let before = p.marking().clone();
    let behaviour = net
        .net()
        .tasks()
        .iter()
        .position(|t| &*t.template == "behaviour")
        .expect("a behaviour") as u32;
    let odd = [
        (TaskId(3), "okk"),
        (TaskId(behaviour), TaskOutcome::Ok.event()),
        (TaskId(9_999), TaskOutcome::Fail.event()),
    ];
    for (k, (task, event)) in odd.iter().enumerate() {
        let input = Input::Event {
            task: *task,
            event: Cow::Owned(event.to_string()),
        };
        assert!(p.input(k as u64 + 1, input).expect("input").is_empty());
        assert!(
            matches!(p.trace().last(), Some(TraceEntry::Unexpected { input: Input::Event { event: e, .. }, .. }) if e == event),
            "{:?}",
            p.trace().last()
        );
    }
    assert_eq!(p.marking(), &before);
    assert_eq!((p.stats().unexpected, p.stats().dropped), (3, 0));
    // A known outcome nobody waits for now stays a stale one.
    p.input(9, Input::outcome(TaskId(4), TaskOutcome::Ok))
        .expect("input");
    assert_eq!((p.stats().unexpected, p.stats().dropped), (3, 1));
}

#[test]
fn operator_abort_disables_every_running_primitive() {
    let net = generated_mission(13).expect("builds");
    let mut p = Player::new(&net).expect("player");
    let started = p.start(0).expect("start");
    let enabled: HashSet<TaskId> = started
        .iter()
        .filter(|a| a.verb == Verb::Enable)
        .map(|a| a.task)
        .collect();
    assert!(!enabled.is_empty());
    let acts = p
        .input(
            10,
            Input::Operator {
                command: Command::Abort,
            },
        )
        .expect("abort");
    let disabled: HashSet<TaskId> = acts
        .iter()
        .filter(|a| a.verb == Verb::Disable)
        .map(|a| a.task)
        .collect();
    assert_eq!(enabled, disabled, "every enabled primitive is disabled");
    assert_eq!(p.finished(), Some(Outcome::Aborted));
    assert!(p.active_tasks().is_empty());
    // A second abort has nothing to abort.
    p.input(
        11,
        Input::Operator {
            command: Command::Abort,
        },
    )
    .expect("abort");
    assert_eq!(p.stats().dropped, 1);
}

#[test]
fn executive_timer_fires_the_catch_block() {
    let k = |k: PrimitiveKind| k.certified().expect("builtin");
    let mut b = NetBuilder::new();
    let work = b.task(
        k(PrimitiveKind::Behaviour),
        "StationKeeping",
        vec![],
        Source::label("StationKeeping()"),
    );
    let t = b.task(
        k(PrimitiveKind::Timer),
        "Timeout",
        vec![Arg::Number(600.0)],
        Source::label("Timeout(600)"),
    );
    let abort = b.task(
        k(PrimitiveKind::Action),
        "AbortMission",
        vec![],
        Source::label("AbortMission()"),
    );
    let root = b
        .try_catch_do(Source::label("try"), work, t, abort)
        .expect("builds");
    let net = b.finish(root).expect("builds");
    let mut p = Player::new(&net).expect("player");
    p.start(0).expect("start");
    assert_eq!(p.next_timer(), Some(600_000_000_000));
    assert!(
        p.advance(599_999_999_999).expect("advance").is_empty(),
        "not yet"
    );
    let acts = p.advance(600_000_000_000).expect("advance");
    let names: Vec<(String, Verb)> = acts
        .iter()
        .map(|a| (net.net().task(a.task).primitive.to_string(), a.verb))
        .collect();
    assert_eq!(
        names,
        vec![
            ("StationKeeping".to_string(), Verb::Disable),
            ("AbortMission".to_string(), Verb::Enable)
        ]
    );
    let abort_task = acts[1].task;
    p.input(
        700_000_000_000,
        Input::Event {
            task: abort_task,
            event: Cow::Borrowed("ok"),
        },
    )
    .expect("input");
    assert_eq!(p.finished(), Some(Outcome::Ok), "the do block's outcome");
}

#[test]
fn pause_queues_inputs_until_resume() {
    let net = generated_mission(13).expect("builds");
    let mut p = Player::new(&net).expect("player");
    p.start(0).expect("start");
    p.input(
        1,
        Input::Operator {
            command: Command::Pause,
        },
    )
    .expect("pause");
    let acts = p
        .input(
            2,
            Input::Operator {
                command: Command::Abort,
            },
        )
        .expect("queued");
    assert!(acts.is_empty() && p.finished().is_none() && p.is_paused());
    let acts = p
        .input(
            3,
            Input::Operator {
                command: Command::Resume,
            },
        )
        .expect("resume");
    assert!(!acts.is_empty());
    assert_eq!(p.finished(), Some(Outcome::Aborted));
}

#[test]
fn every_marking_the_player_reaches_was_explored_by_the_verifier() {
    let mut runner = proptest::test_runner::TestRunner::deterministic();
    let mut checked = 0;
    while checked < 30 {
        let t = proptest::strategy::ValueTree::current(
            &proptest::strategy::Strategy::new_tree(&common::tree(), &mut runner).expect("tree"),
        );
        let mut b = NetBuilder::new();
        let root = common::build(&mut b, &t);
        let net = b.finish(root).expect("builds");
        if !net.certificate().is_proved() {
            continue; // an eventless loop: the player would spin
        }
        let init = petri::InputMarking::Begin.marking(net.net(), &net.interface());
        let Ok(ss) = explore(
            net.net(),
            &init,
            &ExploreOptions {
                max_states: 200_000,
                ..ExploreOptions::default()
            },
        ) else {
            continue;
        };
        if ss.truncated {
            continue;
        }
        let known: HashSet<Vec<u64>> = (0..ss.len() as u32)
            .map(|s| ss.state_words(s).to_vec())
            .collect();
        let words = |m: &petri::Marking| {
            let mut w = m.words().to_vec();
            w.resize(ss.words(), 0);
            w
        };
        let mut p = Player::new(&net).expect("player");
        let mut env = Env {
            state: checked as u64 + 7,
        };
        p.start(0).expect("start");
        assert!(known.contains(&words(p.marking())));
        for k in 0..200u64 {
            let Some(i) = env.pick(&net, &p) else { break };
            p.input(k, i).expect("input");
            assert!(
                known.contains(&words(p.marking())),
                "the player reached a marking the verifier never saw"
            );
        }
        checked += 1;
    }
}

fn op(command: Command) -> Input {
    Input::Operator { command }
}

/// The transitions fired, in order (the times differ when inputs wait for a Resume).
fn fired(trace: &[TraceEntry]) -> Vec<petri::TransitionId> {
    trace
        .iter()
        .filter_map(|e| match e {
            TraceEntry::Fired { transition, .. } => Some(*transition),
            _ => None,
        })
        .collect()
}

#[test]
fn pause_e1_pause_e2_resume_keeps_e2_for_the_next_resume() {
    let net = generated_mission(13).expect("builds");
    // Two events the mission accepts one after the other, from an unpaused run.
    let (reference, inputs, _) = run(&net, 3, 2);
    assert_eq!(inputs.len(), 2, "{inputs:?}");
    let mut p = Player::new(&net).expect("player");
    p.start(0).expect("start");
    p.input(1, op(Command::Pause)).expect("pause");
    p.input(2, inputs[0].1.clone()).expect("E1");
    p.input(3, op(Command::Pause)).expect("pause");
    p.input(4, inputs[1].1.clone()).expect("E2");
    assert_eq!(p.queued(), 3);
    p.input(5, op(Command::Resume)).expect("resume");
    // E1 ran, the queued Pause paused again, E2 waits.
    assert!(p.is_paused());
    assert_eq!(p.queued(), 1, "E2 is still queued");
    p.input(6, op(Command::Resume)).expect("resume");
    assert!(!p.is_paused() && p.queued() == 0);
    assert_eq!(
        fired(p.trace()),
        fired(&reference),
        "the same firings as unpaused"
    );
}

#[test]
fn pauses_and_resumes_anywhere_lose_no_input() {
    // Any interleaving of Pause and Resume with a run's inputs (events, stale events, an
    // operator abort) fires the same transitions in the same order as the inputs alone,
    // once every pause has been resumed: the reference replay is the unpaused player,
    // whose markings the verifier explored (the test above this file's end).
    for case in 0..200u64 {
        let net = generated_mission(13 + (case % 3) as usize).expect("builds");
        let (reference, mut inputs, _) = run(&net, case + 1, 60);
        if case % 4 == 0 && inputs.len() > 3 {
            let at = inputs.len() / 2;
            inputs.insert(at, (0, op(Command::Abort)));
        }
        // The unpaused reference with the abort in place.
        let mut r = Player::new(&net).expect("player");
        r.start(0).expect("start");
        for (k, (_, i)) in inputs.iter().enumerate() {
            r.input(k as u64 + 1, i.clone()).expect("input");
        }
        let want = fired(r.trace());
        if case % 4 != 0 {
            assert_eq!(want, fired(&reference));
        }
        // Random pauses and resumes between the inputs.
        let mut rng = Env {
            state: case * 7919 + 1,
        };
        let mut p = Player::new(&net).expect("player");
        p.start(0).expect("start");
        let mut now = 1;
        for (_, i) in &inputs {
            for _ in 0..rng.next() % 3 {
                let c = if rng.next().is_multiple_of(2) {
                    Command::Pause
                } else {
                    Command::Resume
                };
                p.input(now, op(c)).expect("command");
                now += 1;
            }
            p.input(now, i.clone()).expect("input");
            now += 1;
            assert_replays(&net, &p, case);
        }
        while p.is_paused() {
            p.input(now, op(Command::Resume)).expect("resume");
            now += 1;
        }
        assert_eq!(p.queued(), 0, "case {case}");
        assert_eq!(fired(p.trace()), want, "case {case}: {inputs:?}");
        assert_replays(&net, &p, case);
    }
}

/// The reference replay: the player's trace replayed on `Marking::fire` from Begin (each
/// `Fired` entry fired there, which must be enabled; an accepted operator Abort puts the
/// root's Abort token) reaches the player's marking.
fn assert_replays(net: &CertifiedNet, p: &Player, case: u64) {
    let mut m = petri::InputMarking::Begin.marking(net.net(), &net.interface());
    for (k, e) in p.trace().iter().enumerate() {
        match e {
            TraceEntry::Fired { transition, .. } => {
                if let Err(e) = m.fire(net.net(), *transition) {
                    panic!("case {case}: entry {k} of the player is not enabled: {e:?}")
                }
            }
            TraceEntry::Aborted { .. } => {
                assert!(
                    m.insert(net.interface().abort),
                    "case {case}: a second Abort"
                )
            }
            _ => {}
        }
    }
    assert!(
        &m == p.marking(),
        "case {case}: Marking::fire reaches another marking than the player"
    );
}

#[test]
fn any_interleaving_of_inputs_timers_and_commands_replays_on_marking_fire() {
    // Events (some stale), Pause, Resume, Abort and executive timers (time jumps past the
    // missions' Timeout(600)) in random order: after every step the player's trace replays
    // on `Marking::fire` to its marking, each input that arrives while paused is queued
    // (none is lost), and once resumed the queue is empty.
    let mut stats = (0, 0, 0, 0);
    for case in 0..150u64 {
        let net = generated_mission(13 * (1 + (case % 3) as usize)).expect("builds");
        let mut env = Env {
            state: case * 104_729 + 3,
        };
        let mut p = Player::new(&net).expect("player");
        p.start(0).expect("start");
        let mut now: u64 = 1;
        for _ in 0..120 {
            if p.finished().is_some() {
                break;
            }
            let before = p.queued();
            let paused = p.is_paused();
            let roll = env.next() % 16;
            let input = match roll {
                0 | 1 => Some(op(Command::Pause)),
                2 | 3 => Some(op(Command::Resume)),
                4 if env.next().is_multiple_of(3) => Some(op(Command::Abort)),
                5 => {
                    now += 700_000_000_000;
                    p.advance(now).expect("timers");
                    None
                }
                _ => {
                    // Mostly answers that let the mission go on, so that it lives long enough
                    // to meet pauses, timers and aborts.
                    let mut i = env.pick(&net, &p);
                    for _ in 0..6 {
                        match &i {
                            Some(Input::Event { event, .. }) if event == "fail" => {
                                i = env.pick(&net, &p)
                            }
                            _ => break,
                        }
                    }
                    i
                }
            };
            if let Some(i) = input {
                let resume = matches!(
                    i,
                    Input::Operator {
                        command: Command::Resume
                    }
                );
                p.input(now, i).expect("input");
                if paused && !resume {
                    assert_eq!(p.queued(), before + 1, "case {case}: queued while paused");
                }
            }
            now += 1_000_000;
            assert_replays(&net, &p, case);
        }
        while p.is_paused() {
            p.input(now, op(Command::Resume)).expect("resume");
            now += 1;
        }
        p.advance(now).expect("timers");
        assert_eq!(p.queued(), 0, "case {case}");
        assert_replays(&net, &p, case);
        stats.0 += p.trace().len();
        stats.1 += p
            .trace()
            .iter()
            .filter(|e| matches!(e, TraceEntry::TimerExpired { .. }))
            .count();
        stats.2 += p
            .trace()
            .iter()
            .filter(|e| matches!(e, TraceEntry::Aborted { .. }))
            .count();
        stats.3 += p
            .trace()
            .iter()
            .filter(|e| {
                matches!(
                    e,
                    TraceEntry::Input {
                        input: Input::Operator {
                            command: Command::Pause
                        },
                        ..
                    }
                )
            })
            .count();
    }
    // The campaign reaches what it is meant to exercise.
    let (entries, timers, aborts, pauses) = stats;
    eprintln!("{entries} trace entries, {timers} timers expired, {aborts} aborts, {pauses} pauses");
    assert!(timers >= 20 && aborts >= 20 && pauses >= 100, "{stats:?}");
}
