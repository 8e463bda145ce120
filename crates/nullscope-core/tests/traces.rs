//! Traces record exactly what the handlers decide: the picture is the algorithm.

mod common;

use common::{prepare, preset, setup};
use nullscope_core::methods::Method;
use nullscope_core::trace::{Event, EventKind, NoTrace};
use nullscope_core::walker::walk_rng;

fn trace(
    method: Method,
    id: &str,
    walk_index: u64,
) -> (Vec<Event>, nullscope_core::methods::WalkResult) {
    let setup = setup(&preset(id));
    let mut events = Vec::new();
    let result = prepare(method, &setup).walk(&mut walk_rng(21, walk_index), &mut events);
    (events, result)
}

#[test]
fn delta_tracking_events_are_nulls_then_one_end() {
    for walk_index in 0..200 {
        let (events, result) = trace(Method::Delta, "loose-majorant", walk_index);
        let (last, nulls) = events.split_last().expect("at least the end");
        assert!(last.kind.is_real() || last.kind == EventKind::Escape);
        assert_eq!(
            nulls.len() as u32 + u32::from(last.kind.is_real()),
            result.tentative
        );
        let mut previous_t = 0.0;
        for (index, event) in nulls.iter().enumerate() {
            assert_eq!(event.kind, EventKind::Null);
            assert!(event.t > previous_t && event.t < 4.0);
            previous_t = event.t;
            // A null point lies between μt and μ̄ in the rejection picture.
            let height = event.height.expect("delta tracking draws a height");
            let sigma_t = event.sigma_t.expect("looked up");
            assert!(height >= sigma_t && height < event.sigma_maj, "{event:?}");
            assert_eq!(event.lookups, index as u32 + 1);
        }
        if last.kind.is_real() {
            let height = last.height.expect("height");
            assert!(height < last.sigma_t.expect("looked up"));
            assert_eq!(result.sample.expect("free path").distance, last.t);
        } else {
            assert_eq!(last.t, 4.0);
            assert_eq!(result.estimate, 1.0);
        }
    }
}

#[test]
fn weighted_delta_shows_points_above_a_non_bounding_majorant() {
    let mut above = 0;
    for walk_index in 0..2000 {
        let (events, result) = trace(Method::WeightedDelta, "non-bounding", walk_index);
        let last = events.last().expect("end");
        assert_eq!(last.weight, result.sample.expect("sample").weight);
        above += events
            .iter()
            .filter(|e| {
                e.height
                    .is_some_and(|h| h > e.sigma_maj && e.sigma_maj > 0.0)
            })
            .count();
    }
    assert!(above > 0, "some tentative collisions land where μt > μ̄");
}

#[test]
fn decomposition_starts_with_its_control_sample() {
    // The step's control is μc = 0.3 on [0, L = 4]: its sample lies past L with chance
    // e^(−1.2) ≈ 0.30, and is then recorded at L, saying so.
    let length = 4.0;
    let mut past = 0;
    for walk_index in 0..100 {
        let (events, _) = trace(Method::Decomposition, "step", walk_index);
        assert_eq!(events[0].kind, EventKind::ControlSample);
        assert_eq!(events[0].lookups, 0);
        assert_eq!(events[0].past_end, events[0].t == length, "{:?}", events[0]);
        assert!(events[0].t <= length);
        past += usize::from(events[0].past_end);
        let end = events.last().expect("end");
        if end.kind.is_real() {
            assert!(end.t <= events[0].t + 1e-12, "the shorter wins");
        }
        assert!(events[1..].iter().all(|event| !event.past_end));
    }
    // 30 expected of 100: 4 standard deviations (4.6) either side.
    assert!((12..=48).contains(&past), "{past} control samples past L");
}

#[test]
fn overlapping_shows_one_candidate_per_component_that_collides() {
    for walk_index in 0..200 {
        let (events, result) = trace(Method::Overlapping, "overlapping", walk_index);
        let candidates: Vec<&Event> = events
            .iter()
            .filter(|e| e.kind == EventKind::Candidate)
            .collect();
        assert!(candidates.len() <= 2);
        for candidate in &candidates {
            assert!(candidate.component.is_some());
        }
        let end = events.last().expect("end");
        if end.kind.is_real() {
            let shortest = candidates.iter().map(|c| c.t).fold(f64::INFINITY, f64::min);
            assert_eq!(end.t, shortest);
            assert_eq!(result.sample.expect("sample").distance, shortest);
            // The winner names the component whose candidate it is (the app's gauge shows that
            // component's μt,k and μmaj,k).
            let winner = candidates
                .iter()
                .find(|c| c.t == shortest)
                .expect("a winner");
            assert_eq!(end.component, winner.component, "walk {walk_index}");
        } else {
            assert!(candidates.is_empty());
        }
    }
}

#[test]
fn ratio_tracking_weights_multiply_along_the_walk() {
    let (events, result) = trace(Method::Ratio, "step", 3);
    let mut weight = 1.0;
    for event in &events[..events.len() - 1] {
        // The walker hands the handler `1/μ̄`, and the handler multiplies by it.
        weight *= 1.0 - event.sigma_t.expect("looked up") * (1.0 / event.sigma_maj);
        assert!((event.weight - weight).abs() < 1e-15);
    }
    assert_eq!(events.last().expect("escape").kind, EventKind::Escape);
    assert_eq!(result.estimate, weight);
}

#[test]
fn tracing_changes_no_number() {
    for &method in Method::ALL {
        let setup = setup(&preset("homogeneous"));
        let prepared = prepare(method, &setup);
        if prepared.check().is_err() {
            continue;
        }
        for walk_index in 0..50 {
            let fast = prepared.walk(&mut walk_rng(4, walk_index), &mut NoTrace);
            let mut events = Vec::new();
            let traced = prepared.walk(&mut walk_rng(4, walk_index), &mut events);
            assert_eq!(fast, traced, "{method}");
            assert!(!events.is_empty());
        }
    }
}

#[test]
fn every_event_a_walk_records_is_one_its_method_names() {
    // The legend and the captions come from `MethodInfo::events`: an event kind missing there
    // would be drawn unnamed.
    for preset_entry in nullscope_core::scene::PRESETS {
        let setup = setup(&preset(preset_entry.id));
        for &method in Method::ALL {
            let Ok(prepared) = method.prepare(&setup) else {
                continue;
            };
            if prepared.check().is_err() {
                continue;
            }
            let info = method.info();
            for walk_index in 0..100 {
                let mut events = Vec::new();
                prepared.walk(&mut walk_rng(8, walk_index), &mut events);
                for event in &events {
                    assert!(
                        info.event(event.kind).is_some(),
                        "{method} on {} records {:?}, which it does not name",
                        preset_entry.id,
                        event.kind
                    );
                }
            }
        }
    }
}
