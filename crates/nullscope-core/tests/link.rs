//! Shareable links: every preset round-trips exactly; a link of format 1 made on 2026-12-18
//! still opens, as links of today must once the format gains a field; newer, damaged and
//! oversized links are refused with what is wrong.

use std::collections::BTreeMap;

use nullscope_core::link::{LINK_VERSION, LinkError, LinkView, SceneLink, base64url_encode};
use nullscope_core::scene::{CHROMATIC_PRESETS, PRESETS, Scene};

fn link_of(id: &str) -> SceneLink {
    let preset = PRESETS
        .iter()
        .chain(CHROMATIC_PRESETS)
        .find(|preset| preset.id == id)
        .expect("a preset");
    SceneLink {
        scene: preset.scene().expect("valid").file,
        method: Some("ratio".into()),
        settings: BTreeMap::from([("step".to_owned(), 0.05)]),
        view: LinkView {
            earlier_walks: Some(false),
            zoom: Some(true),
            cells: None,
            speed: Some(8.0),
        },
    }
}

#[test]
fn every_preset_round_trips_through_a_link() {
    for preset in PRESETS.iter().chain(CHROMATIC_PRESETS) {
        let link = link_of(preset.id);
        let text = link
            .to_link("https://example.org/nullscope/")
            .expect("fits");
        assert!(text.starts_with("https://example.org/nullscope/#scene=1."));
        assert!(
            text.len() < 2000,
            "{}: {} characters",
            preset.id,
            text.len()
        );
        let read = SceneLink::parse(&text).expect("reads back");
        assert_eq!(read, link, "{}", preset.id);
        // The fragment alone, and the bare payload, read the same.
        // A query parameter that ends in `scene=` before the fragment is not taken for it.
        let decoy = text.replace("#scene=", "?myscene=2.xyz#scene=");
        assert_eq!(SceneLink::parse(&decoy).unwrap(), link);
        let fragment = &text[text.find('#').unwrap()..];
        assert_eq!(SceneLink::parse(fragment).unwrap(), link);
        assert_eq!(SceneLink::parse(&link.payload().unwrap()).unwrap(), link);
        // And the scene is the preset's, to the bit: the same exact T(L).
        let again = Scene::new(read.scene).expect("valid");
        let scene = preset.scene().unwrap();
        assert_eq!(depths(&again.media), depths(&scene.media));
    }
}

/// `link_of("step")` as format 1 wrote it on 2026-12-18 (`link_of("step").payload()`). It must
/// open as long as format 1 is read.
const STEP_LINK_V1: &str = "#scene=1.VY_BisMwDER_pehsjJs0UPIbewyheFM18a5tBVttlg3-98o9tSc9ScMws0OeMCL0O0QbZMIX43qgB6bDjWZQ4DHOvEB_0kYB_rGLEzuK0A87rA4n3FzGi3cRbZLjYERndDeq4fhBrTZCje7eyOhG6PTSNeNY1A4LBZolEd0z9EYfy6jA-m-8Ul3PCoL9oWQj18gTxcwvbnVXVN05kf98Gd0W-QXkha5SMFnJL8UyspSZc1VnKV2Vpro8HG71KIW8w3TZrP8V1c36jAr-iQL0nO7CeUUUy7M2pTwB";

#[test]
fn a_link_of_format_1_still_opens() {
    let read = SceneLink::parse(STEP_LINK_V1).expect("a format-1 link opens");
    assert_eq!(read, link_of("step"));
}

#[test]
fn a_link_with_fields_this_build_does_not_know_still_opens() {
    // A later format adds a field at the top and one in the view: this build ignores them.
    let mut json: serde_json::Value = serde_json::to_value(link_of("step")).unwrap();
    json["lesson"] = serde_json::json!({"id": "course", "step": 3});
    json["view"]["presenter"] = serde_json::json!(true);
    let deflated = miniz_oxide::deflate::compress_to_vec(json.to_string().as_bytes(), 9);
    let text = format!("#scene={LINK_VERSION}.{}", base64url_encode(&deflated));
    assert_eq!(SceneLink::parse(&text).expect("opens"), link_of("step"));
    // A link that gives only the scene takes every default.
    let bare = serde_json::json!({"scene": link_of("step").scene});
    let deflated = miniz_oxide::deflate::compress_to_vec(bare.to_string().as_bytes(), 9);
    let read = SceneLink::parse(&format!("1.{}", base64url_encode(&deflated))).unwrap();
    assert_eq!(read.method, None);
    assert_eq!(read.view, LinkView::default());
}

#[test]
fn newer_damaged_and_oversized_links_are_refused_saying_why() {
    let payload = link_of("step").payload().unwrap();
    let newer = format!("#scene=2.{}", &payload[2..]);
    assert_eq!(SceneLink::parse(&newer), Err(LinkError::Newer { found: 2 }));
    let error = SceneLink::parse("https://example.org/").unwrap_err();
    assert_eq!(error, LinkError::NoPayload);
    let cut = format!("#scene={}", &payload[..payload.len() / 2]);
    assert!(matches!(SceneLink::parse(&cut), Err(LinkError::Damaged(_))));
    let altered = format!("#scene={}*{}", &payload[..10], &payload[11..]);
    let message = SceneLink::parse(&altered).unwrap_err().to_string();
    assert!(message.contains("not base64url"), "{message}");
    assert!(matches!(
        SceneLink::parse("#scene=x.abc"),
        Err(LinkError::BadVersion(_))
    ));
    // A 100 000-point profile does not fit in a link.
    let points: Vec<[f64; 2]> = (0..100_000)
        .map(|i| {
            let t = 4.0 * f64::from(i) / 99_999.0;
            [
                t,
                1.0 + (7.3 * t).sin() * 0.5 + (0.37 * f64::from(i)).sin() * 0.01,
            ]
        })
        .collect();
    let mut link = link_of("step");
    link.scene.extinction = vec![nullscope_core::ComponentSpec::PiecewiseLinear(points)];
    assert!(matches!(link.payload(), Err(LinkError::TooLong { .. })));
}

/// The optical depth of each distinct medium: one for a grey scene, one per channel.
fn depths(media: &nullscope_core::Media) -> Vec<f64> {
    media
        .as_slice()
        .iter()
        .map(nullscope_core::Medium::total_optical_depth)
        .collect()
}
