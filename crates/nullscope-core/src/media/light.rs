#![forbid(unsafe_code)]
//! A point light beside the ray and the distance pdfs aimed at it (docs/theory.md §7): the
//! single-scattered radiance `L_ss = ∫_0^L T μs f`, the equiangular pdf, and a piecewise-constant
//! pdf the user draws.

use serde::{Deserialize, Serialize};

use crate::error::SceneError;
use crate::media::majorant::{MAX_CELLS, PiecewiseConstant};

/// A light as a scene file describes it: `"light": {"at": 2, "distance": 0.3, "intensity": 1}`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LightSpec {
    /// `t_l`: the foot of the light on the ray's line (inside `[0, L]` or not).
    pub at: f64,
    /// `D > 0`: the light's perpendicular distance from the ray.
    pub distance: f64,
    /// `I ≥ 0`: its intensity. Default 1.
    #[serde(default = "one")]
    pub intensity: f64,
    /// A drawn distance pdf: values on equal cells over `[0, L]`, normalised when read. Default
    /// uniform.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pdf: Option<Vec<f64>>,
}

fn one() -> f64 {
    1.0
}

/// A validated point light beside a ray of length `L`.
#[derive(Clone, Debug, PartialEq)]
pub struct Light {
    /// `t_l`.
    pub at: f64,
    /// `D`.
    pub distance: f64,
    /// `I`.
    pub intensity: f64,
    /// The drawn pdf, a density on `[0, L]` that integrates to 1.
    pub drawn: PiecewiseConstant,
}

impl Light {
    /// Checks a light on a ray of length `length`; errors name the field (`light.distance`).
    pub fn new(spec: &LightSpec, length: f64) -> Result<Self, SceneError> {
        if !spec.at.is_finite() {
            return Err(SceneError::invalid(
                "light.at",
                format!("must be finite, got {}", spec.at),
            ));
        }
        if !(spec.distance.is_finite() && spec.distance > 0.0) {
            return Err(SceneError::invalid(
                "light.distance",
                format!(
                    "must be a finite number greater than 0 (the light is beside the ray, not on \
                     it), got {}",
                    spec.distance
                ),
            ));
        }
        if !(spec.intensity.is_finite() && spec.intensity >= 0.0) {
            return Err(SceneError::invalid(
                "light.intensity",
                format!("must be a finite number ≥ 0, got {}", spec.intensity),
            ));
        }
        let cells = spec.pdf.clone().unwrap_or_else(|| vec![1.0]);
        if cells.is_empty() || cells.len() > MAX_CELLS {
            return Err(SceneError::invalid(
                "light.pdf",
                format!("needs between 1 and {MAX_CELLS} cells, got {}", cells.len()),
            ));
        }
        for (index, value) in cells.iter().enumerate() {
            if !(value.is_finite() && *value >= 0.0) {
                return Err(SceneError::invalid(
                    format!("light.pdf[{index}]"),
                    format!("must be a finite number ≥ 0, got {value}"),
                ));
            }
        }
        let total: f64 = cells.iter().sum();
        if !(total > 0.0 && total.is_finite()) {
            return Err(SceneError::invalid(
                "light.pdf",
                "every cell is 0: a pdf must be positive somewhere",
            ));
        }
        // Normalised: the cells' mean value is 1/L.
        let scale = cells.len() as f64 / (total * length);
        let drawn =
            PiecewiseConstant::uniform(length, cells.iter().map(|value| value * scale).collect());
        Ok(Self {
            at: spec.at,
            distance: spec.distance,
            intensity: spec.intensity,
            drawn,
        })
    }

    /// `f(t) = I / (4π (D² + (t − t_l)²))`: the radiance the light sends through an isotropic
    /// phase function toward the ray, unattenuated, per unit `μs`.
    #[inline]
    pub fn radiance_factor(&self, t: f64) -> f64 {
        let dt = t - self.at;
        self.intensity / (4.0 * std::f64::consts::PI * (self.distance * self.distance + dt * dt))
    }

    /// The equiangular pdf on `[a, b]`.
    pub fn equiangular(&self, a: f64, b: f64) -> Equiangular {
        Equiangular {
            at: self.at,
            distance: self.distance,
            a,
            b,
            theta_a: ((a - self.at) / self.distance).atan(),
            theta_b: ((b - self.at) / self.distance).atan(),
        }
    }

    /// A distance drawn from the drawn pdf restricted to `[x, L]`, and its density there; `None`
    /// where the drawn pdf has no mass beyond `x`.
    #[inline]
    pub fn sample_drawn(&self, x: f64, u: f64) -> Option<(f64, f64)> {
        let before = self.drawn.integral_to(x);
        let beyond = 1.0 - before;
        if beyond.is_nan() || beyond <= 1e-15 {
            return None;
        }
        let length = self.drawn.length();
        let y = self
            .drawn
            .invert_integral(before + u * beyond)
            .unwrap_or(length)
            .clamp(x, length);
        Some((y, self.drawn.eval(y) / beyond))
    }
}

/// The equiangular pdf of a point light on `[a, b]` (Kulla and Fajardo 2012):
/// `p(y) = D / ((θ_b − θ_a)(D² + (y − t_l)²))`, uniform in the angle under which the light sees
/// the ray.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Equiangular {
    at: f64,
    distance: f64,
    a: f64,
    b: f64,
    theta_a: f64,
    theta_b: f64,
}

impl Equiangular {
    /// `y = t_l + D tan((1 − u) θ_a + u θ_b)`, in `[a, b]`.
    #[inline]
    pub fn sample(&self, u: f64) -> f64 {
        let theta = (1.0 - u) * self.theta_a + u * self.theta_b;
        (self.at + self.distance * theta.tan()).clamp(self.a, self.b)
    }

    /// `p(y)`.
    #[inline]
    pub fn pdf(&self, y: f64) -> f64 {
        let dy = y - self.at;
        self.distance / ((self.theta_b - self.theta_a) * (self.distance * self.distance + dy * dy))
    }

    /// `F(y) = (atan((y − t_l)/D) − θ_a)/(θ_b − θ_a)`.
    pub fn cdf(&self, y: f64) -> f64 {
        let y = y.clamp(self.a, self.b);
        (((y - self.at) / self.distance).atan() - self.theta_a) / (self.theta_b - self.theta_a)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn light(at: f64, distance: f64) -> Light {
        Light::new(
            &LightSpec {
                at,
                distance,
                intensity: 2.0,
                pdf: Some(vec![1.0, 3.0]),
            },
            4.0,
        )
        .unwrap()
    }

    #[test]
    fn the_equiangular_pdf_integrates_to_one_and_inverts_its_cdf() {
        for (at, distance) in [(2.0, 0.1), (6.0, 0.5), (-1.0, 2.0)] {
            let equiangular = light(at, distance).equiangular(0.0, 4.0);
            let n = 200_000;
            let integral: f64 = (0..n)
                .map(|i| equiangular.pdf(4.0 * (i as f64 + 0.5) / n as f64) * 4.0 / n as f64)
                .sum();
            assert!((integral - 1.0).abs() < 1e-6, "{integral}");
            for u in [0.0, 0.1, 0.5, 0.9, 0.999] {
                let y = equiangular.sample(u);
                assert!((equiangular.cdf(y) - u).abs() < 1e-12, "u = {u}");
            }
        }
    }

    #[test]
    fn the_drawn_pdf_is_normalised_and_sampled_beyond_x() {
        let light = light(2.0, 0.3);
        assert!((light.drawn.integral() - 1.0).abs() < 1e-15);
        let (y, density) = light.sample_drawn(3.0, 0.5).unwrap();
        assert!((3.0..=4.0).contains(&y));
        // Beyond 3 the density is 3/8 of unit mass, renormalised by the 3/8 left: 1.
        assert!((density - 1.0).abs() < 1e-12, "{density}");
        assert_eq!(
            light.radiance_factor(2.0),
            2.0 / (4.0 * std::f64::consts::PI * 0.09)
        );
    }
}
