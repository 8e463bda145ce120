#![forbid(unsafe_code)]
//! Shareable links: a scene, its method and settings and the view, packed into one line of text
//! that a browser puts in the URL fragment (`…/#scene=1.VY_B…`) and the native app copies and opens
//! (`nullscope open 'LINK'`).
//!
//! The payload is the JSON of a [`SceneLink`], deflated and written in URL-safe base64 without
//! padding, after the format's version and a dot. Every field but the scene has a default, and
//! unknown fields are ignored, so a link made today still opens once the format gains a field;
//! a link of a newer version than this build reads is refused with both versions named.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::services::scene::SceneFile;

/// The version of the link format this build writes and reads.
pub const LINK_VERSION: u32 = 1;

/// The key of the URL fragment that holds the payload: `#scene=…`.
pub const LINK_KEY: &str = "scene=";

/// The longest payload, in characters, that a link carries; a scene that needs more (a long
/// imported profile) is better sent as a file.
pub const MAX_LINK_CHARS: usize = 64 * 1024;

/// The most bytes a payload inflates to.
const MAX_INFLATED_BYTES: usize = 8 * 1024 * 1024;

/// What a link holds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SceneLink {
    /// The scene, majorant and control included.
    pub scene: SceneFile,
    /// The method's name, as the command line spells it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub method: Option<String>,
    /// Method settings given (the others take their defaults), by key.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub settings: BTreeMap<String, f64>,
    /// How the app shows it.
    #[serde(default)]
    pub view: LinkView,
}

/// The view a link restores; each field left out keeps the app's default.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct LinkView {
    /// Whether earlier walks are drawn, faded.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub earlier_walks: Option<bool>,
    /// Whether the μt axis zooms past a thin spike.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub zoom: Option<bool>,
    /// Whether the cell strip shows.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cells: Option<bool>,
    /// The animation's speed, in events per second.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub speed: Option<f64>,
}

/// Why a text is not a link that this build opens, or a scene cannot be made one.
#[derive(Debug, thiserror::Error, PartialEq)]
#[non_exhaustive]
pub enum LinkError {
    /// No `scene=` in the text.
    #[error("not a nullscope link: it has no `#scene=`")]
    NoPayload,
    /// The version is missing or not a number.
    #[error("the link's format version is missing or unreadable (`{0}`)")]
    BadVersion(String),
    /// A newer format.
    #[error(
        "the link is of format {found}, newer than this nullscope reads ({LINK_VERSION}): \
         update nullscope"
    )]
    Newer {
        /// The link's version.
        found: u32,
    },
    /// Not base64, not deflate, or too large once inflated.
    #[error("the link is damaged (cut short or altered?): {0}")]
    Damaged(String),
    /// The JSON inside does not describe a scene.
    #[error("the link's scene is not valid: {0}")]
    Scene(String),
    /// Too long a link.
    #[error(
        "the scene needs a link of {chars} characters, more than the {MAX_LINK_CHARS} a link \
         carries: save it as a file and send that"
    )]
    TooLong {
        /// The characters it needs.
        chars: usize,
    },
}

impl SceneLink {
    /// The payload, `VERSION.BASE64`, that follows `#scene=`.
    pub fn payload(&self) -> Result<String, LinkError> {
        let json = serde_json::to_vec(self).map_err(|error| LinkError::Scene(error.to_string()))?;
        let deflated = miniz_oxide::deflate::compress_to_vec(&json, 9);
        let payload = format!("{LINK_VERSION}.{}", base64url_encode(&deflated));
        if payload.len() > MAX_LINK_CHARS {
            return Err(LinkError::TooLong {
                chars: payload.len(),
            });
        }
        Ok(payload)
    }

    /// The link on `base` (the web build's address, or `nullscope:` for the native app):
    /// `BASE#scene=PAYLOAD`.
    pub fn to_link(&self, base: &str) -> Result<String, LinkError> {
        Ok(format!("{base}#{LINK_KEY}{}", self.payload()?))
    }

    /// Reads a link, or the fragment of one, or the bare payload: whatever holds `scene=` (its
    /// value ends at the next `&`), or starts with the version.
    pub fn parse(text: &str) -> Result<Self, LinkError> {
        let text = text.trim();
        // The fragment's `scene=` (after the `#`), not a query parameter that ends the same way.
        let fragment = text.find('#').map_or(text, |at| &text[at + 1..]);
        let in_fragment = fragment
            .split('&')
            .find_map(|parameter| parameter.strip_prefix(LINK_KEY));
        let payload = match in_fragment {
            Some(payload) => payload,
            None if text
                .split('.')
                .next()
                .is_some_and(|v| v.parse::<u32>().is_ok()) =>
            {
                text
            }
            None => return Err(LinkError::NoPayload),
        };
        let payload = payload.split('&').next().unwrap_or_default();
        let (version, data) = payload
            .split_once('.')
            .ok_or_else(|| LinkError::BadVersion(payload.chars().take(12).collect()))?;
        let version: u32 = version
            .parse()
            .map_err(|_| LinkError::BadVersion(version.chars().take(12).collect()))?;
        if version > LINK_VERSION {
            return Err(LinkError::Newer { found: version });
        }
        if version == 0 {
            return Err(LinkError::BadVersion("0".into()));
        }
        let deflated = base64url_decode(data).map_err(LinkError::Damaged)?;
        let json =
            miniz_oxide::inflate::decompress_to_vec_with_limit(&deflated, MAX_INFLATED_BYTES)
                .map_err(|error| LinkError::Damaged(format!("{:?}", error.status)))?;
        serde_json::from_slice(&json).map_err(|error| LinkError::Scene(error.to_string()))
    }
}

/// URL-safe base64 (RFC 4648 §5), written without padding and read with or without it.
const BASE64URL: base64::engine::GeneralPurpose = base64::engine::GeneralPurpose::new(
    &base64::alphabet::URL_SAFE,
    base64::engine::GeneralPurposeConfig::new()
        .with_encode_padding(false)
        .with_decode_padding_mode(base64::engine::DecodePaddingMode::Indifferent),
);

/// URL-safe base64 (RFC 4648 §5) without padding.
pub fn base64url_encode(bytes: &[u8]) -> String {
    base64::Engine::encode(&BASE64URL, bytes)
}

/// The inverse of [`base64url_encode`]; an error names the first character that is not in the
/// alphabet (counted from 1), or a length no encoding has.
pub fn base64url_decode(text: &str) -> Result<Vec<u8>, String> {
    use base64::DecodeError;
    base64::Engine::decode(&BASE64URL, text).map_err(|error| match error {
        DecodeError::InvalidByte(at, byte) | DecodeError::InvalidLastSymbol(at, byte) => format!(
            "`{}` at character {} is not base64url",
            char::from(byte),
            at + 1
        ),
        DecodeError::InvalidLength(_) => format!("a base64 text of {} characters", text.len()),
        DecodeError::InvalidPadding => "base64 padding where none belongs".to_owned(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64url_round_trips_every_length_and_refuses_strangers() {
        for length in 0..40 {
            let bytes: Vec<u8> = (0..length).map(|i| (i * 37 + 11) as u8).collect();
            let text = base64url_encode(&bytes);
            assert!(!text.contains(['+', '/', '=']));
            assert_eq!(base64url_decode(&text).unwrap(), bytes, "length {length}");
        }
        // RFC 4648's test vector, in the URL-safe alphabet.
        assert_eq!(base64url_encode(b"foobar"), "Zm9vYmFy");
        assert_eq!(base64url_encode(b"fo"), "Zm8");
        assert!(
            base64url_decode("Zm9v*mFy")
                .unwrap_err()
                .contains("character 5")
        );
        assert!(base64url_decode("Z").is_err());
    }
}
