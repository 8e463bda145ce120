#![forbid(unsafe_code)]
//! The strip of the "physical interpretation" above the plot: real and fictitious particles, and
//! the photon flying through.

use egui::{Color32, Pos2, Rect, Stroke};
use egui_plot::PlotTransform;

use super::walk_layer::kind_color;
use crate::app::glossary::{Term, explain_rect};
use crate::app::model::Model;
use crate::app::palette::{self, MAJ};
use nullscope_core::{EventKind, Setup};

/// Height of the strip's legend row.
const STRIP_LEGEND: f32 = 20.0;

/// A fixed pseudo-random number in `[0, 1)` for particle `k`, coordinate `axis`.
fn hash01(k: u64, axis: u64) -> f64 {
    let mut x = k
        .wrapping_mul(0x9E37_79B9_7F4A_7C15)
        .wrapping_add(axis.wrapping_mul(0xBF58_476D_1CE4_E5B9));
    x ^= x >> 30;
    x = x.wrapping_mul(0xBF58_476D_1CE4_E5B9);
    x ^= x >> 27;
    x = x.wrapping_mul(0x94D0_49BB_1331_11EB);
    x ^= x >> 31;
    (x >> 11) as f64 / (1u64 << 53) as f64
}

/// The strip's drawing area, under its legend row.
pub(super) fn strip_inner(rect: Rect, screen_from_plot: &PlotTransform) -> Rect {
    Rect::from_x_y_ranges(
        screen_from_plot.frame().x_range(),
        (rect.top() + STRIP_LEGEND)..=(rect.bottom() - 3.0),
    )
}

/// The distance `D` drawn at the strip's top: a quarter of the ray's length.
fn strip_distance(length: f64) -> f64 {
    0.25 * length
}

/// Where the light is drawn in the strip: above its foot `t_l`, at a height `D` above the ray's
/// line (the strip's top is `D = L/4`; a farther light is drawn there).
pub(super) fn light_screen_position(
    inner: Rect,
    screen_from_plot: &PlotTransform,
    at: f64,
    distance: f64,
    length: f64,
) -> Pos2 {
    let ray = inner.center().y;
    let room = ray - inner.top() - 6.0;
    let height = (distance / strip_distance(length)).min(1.0) as f32 * room;
    Pos2::new(screen_from_plot.position_from_point_x(at), ray - height)
}

/// The light's foot `t_l` and distance `D` for a screen position in the strip.
pub(super) fn light_from_screen(
    inner: Rect,
    screen_from_plot: &PlotTransform,
    position: Pos2,
    length: f64,
) -> (f64, f64) {
    let ray = inner.center().y;
    let room = (ray - inner.top() - 6.0).max(1.0);
    let at = screen_from_plot.value_from_position(position).x;
    let distance = (f64::from((ray - position.y) / room) * strip_distance(length))
        .clamp(1e-3 * length, strip_distance(length));
    (at, distance)
}

/// The strip of the "physical interpretation": real particles of density `μt` (filled) and
/// fictitious ones of density `μn = μ̄ − μt` (hollow), so that together they make the
/// homogenised medium `μ̄`; and the photon flying through.
pub(super) fn strip_ui(
    ui: &egui::Ui,
    rect: Rect,
    screen_from_plot: &PlotTransform,
    model: &Model,
    setup: &Setup,
    sigma_t_samples: Option<&[[f64; 2]]>,
) {
    let painter = ui.painter_at(rect);
    let inner = strip_inner(rect, screen_from_plot);
    painter.rect_filled(inner, 3.0, Color32::from_gray(250));
    painter.rect_stroke(
        inner,
        3.0,
        Stroke::new(1.0, Color32::from_gray(180)),
        egui::StrokeKind::Inside,
    );
    let length = setup.length();
    let screen_x_from_t = |t: f64| screen_from_plot.position_from_point_x(t);
    for violation in &setup.diagnostics().bound.violations {
        let band = Rect::from_x_y_ranges(
            screen_x_from_t(violation.t_min)..=screen_x_from_t(violation.t_max),
            inner.y_range(),
        );
        painter.rect_filled(band, 0.0, palette::NOT_BOUNDING);
    }
    let chromatic = setup.is_chromatic();
    // A method that walks no majorant (ray marching, the power series' evaluation points, …)
    // sees no fictitious particles: only the real ones are drawn.
    let fictitious = model.method.info().uses_majorant;
    let media = setup.channel_media();
    let top = media
        .iter()
        .map(|medium| medium.max_on(0.0, length).0)
        .fold(
            setup.majorant.values().iter().copied().fold(0.0, f64::max),
            f64::max,
        )
        .max(1e-9);
    // Under the dots, the density itself: each column of pixels tinted by the largest μt/top it
    // holds, so that a spike thinner than the dots' spacing still shows as a dark line.
    if !chromatic && let Some(samples) = sigma_t_samples {
        density_tint_ui(&painter, inner, screen_from_plot, samples, top);
    }
    // Candidate sites at a fixed rate; each is real with probability μt/top and fictitious with
    // probability μn/top, as in the course's figure.
    let sites = ((inner.width() * inner.height()) / 40.0).clamp(50.0, 1500.0) as u64;
    let margin = 6.0;
    for k in 0..sites {
        let t = hash01(k, 1) * length;
        let y = inner.top() + margin + hash01(k, 2) as f32 * (inner.height() - 2.0 * margin);
        let u = hash01(k, 3) * top;
        // Through a chromatic medium each site belongs to one channel, and is real at that
        // channel's density.
        let channel = (k % 3) as usize;
        let sigma_t = media[channel].sigma_t(t);
        let sigma_maj = setup.majorant.eval(t);
        let center = Pos2::new(screen_x_from_t(t), y);
        if u < sigma_t {
            let color = if chromatic {
                palette::channel(channel)
            } else {
                palette::SIGMA_T
            };
            painter.circle_filled(center, 2.8, color);
        } else if fictitious && u < sigma_maj {
            // Through a chromatic medium a fictitious particle is of its site's channel too: a
            // ring in that channel's colour.
            let color = if chromatic {
                palette::channel(channel)
            } else {
                palette::MAJORANT
            };
            painter.circle_stroke(center, 2.8, Stroke::new(1.3, color));
        }
    }
    // The photon and the events of its walk so far.
    let animation = &model.animation;
    let flies = model.method.info().flies();
    if flies && (!animation.visible().is_empty() || animation.result.is_some()) {
        let y = inner.center().y;
        let x = screen_x_from_t(animation.photon_t());
        let testing = animation.current().is_some_and(|(_, testing)| testing);
        let visible = animation.visible();
        for (index, event) in visible.iter().enumerate() {
            let at = Pos2::new(screen_x_from_t(event.t), y);
            // The collision under test keeps its outcome hidden, as in the plot below.
            if testing && index + 1 == visible.len() {
                painter.circle_stroke(at, 6.0, Stroke::new(2.5, palette::TESTING));
                continue;
            }
            let color = kind_color(event);
            if event.kind.is_real() {
                // The plot's marker (absorption a square, scattering a diamond), not a dot like
                // the particles'.
                super::legend::glyph_ui(
                    &painter,
                    Rect::from_center_size(at, egui::Vec2::splat(13.0)),
                    color,
                    super::legend::event_glyph(event.kind),
                );
            } else if event.kind == EventKind::Null {
                painter.circle_stroke(at, 4.0, Stroke::new(1.5, color));
            }
        }
        photon(&painter, Pos2::new(x, y), 6.0);
    }
    // The light, a star above its foot, with the line to the ray; its position is in the legend.
    let light = setup.light();
    if let Some(light) = &light {
        let at = light_screen_position(inner, screen_from_plot, light.at, light.distance, length);
        let foot = Pos2::new(at.x, inner.center().y);
        painter.add(egui::Shape::dashed_line(
            &[at, foot],
            Stroke::new(1.2, palette::LIGHT),
            3.0,
            3.0,
        ));
        star(&painter, at, 10.0, Color32::from_gray(40));
        star(&painter, at, 8.0, palette::LIGHT);
        // Its distance off the ray beside it, on the strip itself: the strip's height is that
        // distance, so the star's value is said where the star is dragged.
        let galley = painter.layout_no_wrap(
            format!("D = {:.3}", light.distance),
            egui::FontId::proportional(12.0),
            Color32::from_gray(40),
        );
        let size = galley.size();
        let left = if at.x + 12.0 + size.x <= inner.right() - 2.0 {
            at.x + 12.0
        } else {
            at.x - 12.0 - size.x
        };
        let y = (at.y - 0.5 * size.y).clamp(inner.top() + 1.0, inner.bottom() - 1.0 - size.y);
        let label = Rect::from_min_size(Pos2::new(left, y), size);
        painter.rect_filled(label.expand(1.0), 2.0, Color32::from_white_alpha(220));
        painter.galley(label.min, galley, Color32::from_gray(40));
    }
    // The strip's legend, on a row above it.
    let font = egui::FontId::proportional(14.0);
    let y = rect.top() + STRIP_LEGEND * 0.5;
    let mut x = inner.left();
    let entry = |x: &mut f32, marker: &dyn Fn(Pos2), text: &str, color: Color32, term: Term| {
        // An entry the row has no room for is left out whole, not cut at the strip's edge.
        let width = painter
            .layout_no_wrap(text.to_owned(), font.clone(), color)
            .size()
            .x;
        if *x + 13.0 + width > rect.right() {
            *x = f32::INFINITY;
            return;
        }
        marker(Pos2::new(*x + 5.0, y));
        let drawn = painter.text(
            Pos2::new(*x + 13.0, y),
            egui::Align2::LEFT_CENTER,
            text,
            font.clone(),
            color,
        );
        explain_rect(
            ui,
            Rect::from_min_max(Pos2::new(*x, drawn.top()), drawn.max),
            text,
            term,
        );
        *x = drawn.right() + 18.0;
    };
    if chromatic {
        for channel in 0..3 {
            let color = palette::channel(channel);
            entry(
                &mut x,
                &|at| {
                    painter.circle_filled(at, 3.5, color);
                },
                &format!("real, μt,{}", nullscope_core::CHANNEL_NAMES[channel]),
                color,
                Term::Real,
            );
        }
    } else {
        entry(
            &mut x,
            &|at| {
                painter.circle_filled(at, 3.5, palette::SIGMA_T);
            },
            "real particles, density μt",
            palette::SIGMA_T,
            Term::Real,
        );
    }
    if flies {
        entry(
            &mut x,
            &|at| photon(&painter, at, 5.0),
            "the photon",
            Color32::BLACK,
            Term::Photon,
        );
        // The walk's null collisions so far, small grey rings on the strip's middle line.
        if animation
            .visible()
            .iter()
            .any(|event| event.kind == EventKind::Null)
        {
            entry(
                &mut x,
                &|at| {
                    painter.circle_stroke(at, 4.0, Stroke::new(1.5, palette::NULL));
                },
                "its null collisions",
                Color32::from_gray(60),
                Term::Null,
            );
        }
    }
    if let Some(light) = &light {
        // In full where the row has room, else shorter, with no symbol it does not define.
        // The fictitious particles' entry after it keeps room for its shortest form.
        let fictitious_room = if fictitious {
            painter
                .layout_no_wrap(
                    "fictitious particles".to_owned(),
                    font.clone(),
                    Color32::BLACK,
                )
                .size()
                .x
                + 13.0
                + 18.0
        } else {
            0.0
        };
        let room = rect.right() - x - 13.0 - fictitious_room;
        let text = [
            format!(
                "point light beside t = t_l = {:.2}, at distance D = {:.3} off the ray (drag it)",
                light.at, light.distance
            ),
            format!(
                "light beside t_l = {:.2}, D = {:.3} off the ray",
                light.at, light.distance
            ),
            // No symbol that the row has no room to define.
            format!(
                "light at t = {:.2}, {:.3} off the ray",
                light.at, light.distance
            ),
            "light, D off the ray".to_owned(),
            "light".to_owned(),
        ]
        .into_iter()
        .find(|text| {
            painter
                .layout_no_wrap(text.clone(), font.clone(), Color32::BLACK)
                .size()
                .x
                <= room
        });
        if let Some(text) = text {
            entry(
                &mut x,
                &|at| {
                    star(&painter, at, 7.0, Color32::from_gray(40));
                    star(&painter, at, 5.5, palette::LIGHT);
                },
                &text,
                Color32::from_gray(40),
                Term::Light,
            );
        }
    }
    // Last, the longest entry: where the row is short, it is the one shortened, then left out
    // (never cut after its first half).
    if fictitious {
        // Through a chromatic medium each site belongs to one channel, drawn in its colour: its
        // own μt.
        let sigma_t = if chromatic {
            "μt of the channel in the ring's colour"
        } else {
            "μt"
        };
        let density = format!("density μn = {MAJ} − {sigma_t}");
        let short_density = format!("μn = {MAJ} − {sigma_t}");
        let width = |text: &str| {
            painter
                .layout_no_wrap(text.to_owned(), font.clone(), palette::MAJORANT)
                .size()
                .x
        };
        let forms: [(&str, &str); 3] = [
            ("fictitious particles,", &density),
            ("fictitious,", &short_density),
            ("fictitious particles", ""),
        ];
        // The density follows the comma at a word's space: 5 px, not an entry's marker and gap.
        let fits = |(name, density): &(&str, &str)| {
            let extra = if density.is_empty() {
                0.0
            } else {
                5.0 + width(density)
            };
            x + 13.0 + width(name) + extra <= rect.right()
        };
        if let Some((name, density)) = forms.iter().find(|form| fits(form)) {
            entry(
                &mut x,
                &|at| {
                    let color = if chromatic {
                        Color32::from_gray(90)
                    } else {
                        palette::MAJORANT
                    };
                    painter.circle_stroke(at, 3.5, Stroke::new(1.3, color));
                },
                name,
                palette::MAJORANT,
                Term::Fictitious,
            );
            if !density.is_empty() {
                x -= 26.0;
                entry(&mut x, &|_| {}, density, palette::MAJORANT, Term::SigmaN);
            }
        }
    }
    // The strip's scale, where the row has room for it: dots are drawn in proportion to μ, and
    // a strip packed full would be μ = top (a thin spike's scene is sparse elsewhere).
    let top_value = nullscope_core::describe::number(top);
    let dots = if fictitious {
        "dots for μt and μn"
    } else {
        "dots for μt"
    };
    let scale = format!("strip scale: tint for μt, {dots}; packed full is μ = {top_value}");
    let medium_scale = format!("strip scale: packed full is μ = {top_value}");
    // Shorter where the row is short; on the strip's own top right where the row has no room.
    let short_scale = format!("packed full: μ = {top_value}");
    let width = |text: &str| {
        painter
            .layout_no_wrap(text.to_owned(), font.clone(), Color32::BLACK)
            .size()
            .x
    };
    let weak = ui.visuals().weak_text_color();
    if let Some(text) = [scale, medium_scale, short_scale.clone()]
        .into_iter()
        .find(|text| x + width(text) <= rect.right())
    {
        painter.text(Pos2::new(x, y), egui::Align2::LEFT_CENTER, text, font, weak);
    } else {
        let small = egui::FontId::proportional(12.0);
        let galley = painter.layout_no_wrap(short_scale, small, weak);
        let at = Pos2::new(inner.right() - 4.0 - galley.size().x, inner.top() + 1.0);
        let backdrop = Rect::from_min_size(at, galley.size()).expand(1.0);
        painter.rect_filled(backdrop, 2.0, Color32::from_white_alpha(230));
        painter.galley(at, galley, weak);
    }
}

/// The strip's tint of the density sampled at `samples` (`[t, μt]`, in order along t): each
/// column of pixels of `inner` in the colour of μt, as opaque as the largest μt/`top` of the
/// samples and the segments between them that fall in it, in runs of one shade.
fn density_tint_ui(
    painter: &egui::Painter,
    inner: Rect,
    screen_from_plot: &PlotTransform,
    samples: &[[f64; 2]],
    top: f64,
) {
    const SHADES: f64 = 24.0;
    const MOST: f64 = 70.0;
    let left = inner.left().floor();
    let columns = (inner.right().ceil() - left).max(0.0) as usize;
    let mut largest = vec![0.0_f64; columns];
    let column = |t: f64| {
        let x = screen_from_plot.position_from_point_x(t) - left;
        (x.max(0.0) as usize).min(columns.saturating_sub(1))
    };
    for pair in samples.windows(2) {
        let (a, b) = (column(pair[0][0]), column(pair[1][0]));
        let value = pair[0][1].max(pair[1][1]);
        for slot in &mut largest[a.min(b)..=a.max(b).min(columns.saturating_sub(1))] {
            *slot = slot.max(value);
        }
    }
    let shade = |value: f64| ((value / top).clamp(0.0, 1.0) * SHADES).round() as u8;
    let mut start = 0;
    for end in 1..=columns {
        let current = shade(largest[start]);
        if end < columns && shade(largest[end]) == current {
            continue;
        }
        if current > 0 {
            let alpha = (f64::from(current) / SHADES * MOST).round() as u8;
            painter.rect_filled(
                Rect::from_x_y_ranges(
                    left + start as f32..=left + end as f32,
                    inner.y_range().shrink(1.0),
                ),
                0.0,
                palette::SIGMA_T.gamma_multiply_u8(alpha),
            );
        }
        start = end;
    }
}

/// The photon: a black triangle, as in the plot's legend.
fn photon(painter: &egui::Painter, centre: Pos2, radius: f32) {
    painter.add(egui::Shape::convex_polygon(
        vec![
            centre + egui::vec2(0.0, -radius),
            centre + egui::vec2(radius, radius),
            centre + egui::vec2(-radius, radius),
        ],
        Color32::BLACK,
        Stroke::new(1.0, Color32::WHITE),
    ));
}

/// A filled five-pointed star.
pub(super) fn star(painter: &egui::Painter, centre: Pos2, radius: f32, color: Color32) {
    let points: Vec<Pos2> = (0..10)
        .map(|k| {
            let angle = std::f32::consts::PI * (k as f32 / 5.0 - 0.5);
            let r = if k % 2 == 0 { radius } else { 0.45 * radius };
            centre + egui::Vec2::new(angle.cos(), angle.sin()) * r
        })
        .collect();
    // Not convex: drawn as the centre's fan of triangles.
    for k in 0..10 {
        painter.add(egui::Shape::convex_polygon(
            vec![centre, points[k], points[(k + 1) % 10]],
            color,
            Stroke::NONE,
        ));
    }
}
