//! From a validated scene to what to render: the configuration with everything the scene allows, the effect
//! estimates, and the configuration cut down to the effects the scene calls for.

use crate::render::effects::{choose, estimate, EffectChoice, EffectReport, Estimates, MAX_ORDERS};
use crate::render::{render_scene_with_progress, visible_samples, RenderConfig, RenderDrop, Rendered};
use crate::scene::Scene;

/// What a scene renders with, and why.
#[derive(Clone, Debug)]
pub struct RenderPlan {
    /// Every effect the scene allows (the estimates' reference).
    pub full: RenderConfig,
    /// The effects chosen (by `auto` or the scene's list).
    pub config: RenderConfig,
    /// The estimates behind the choice.
    pub estimates: Estimates,
    /// One line per effect: simulated or not, estimate, reason.
    pub report: Vec<EffectReport>,
}

impl Scene {
    /// The drops as the renderer takes them.
    #[must_use]
    pub fn render_drops(&self) -> Vec<RenderDrop> {
        self.drops.iter().map(|d| d.drop.clone()).collect()
    }

    /// The configuration with every effect the scene allows: its samples (rounded up to a square), seed,
    /// lens, exposure time and internal reflections (its `max_internal`; without one all
    /// [`MAX_ORDERS`] under `auto`, which then simulates the orders its estimates call for, and 2 for a list),
    /// exact polarization, 8 wavelengths when a drop disperses.
    #[must_use]
    pub fn full_config(&self) -> RenderConfig {
        let n = (f64::from(self.samples).sqrt().ceil() as u32).max(1);
        let dispersing = self.drops.iter().any(|d| d.drop.disperses);
        let orders = match self.effects {
            EffectChoice::Auto { .. } => MAX_ORDERS,
            EffectChoice::List(_) => 2,
        };
        RenderConfig {
            samples_per_axis: n,
            max_internal: self.max_internal.unwrap_or(orders),
            wavelengths: if dispersing { visible_samples(8) } else { Vec::new() },
            lens: self.lens,
            exposure_s: self.exposure_s,
            seed: self.seed,
            ..RenderConfig::new(self.camera, self.width, self.height)
        }
    }

    /// Estimates the effects at output exposure `exposure` and chooses them.
    #[must_use]
    pub fn plan(&self, exposure: f64) -> RenderPlan {
        let full = self.full_config();
        let drops = self.render_drops();
        let estimates = estimate(&full, &drops, &self.world, self.background.as_ref(), exposure);
        let dispersing = drops.iter().any(|d| d.disperses);
        let (config, report) = choose(&full, &estimates, &self.effects, dispersing);
        RenderPlan { full, config, estimates, report }
    }

    /// Renders the scene with `config` (from [`Scene::plan`], possibly adjusted).
    #[must_use]
    pub fn render(&self, config: &RenderConfig) -> Rendered {
        self.render_with_progress(config, &|_| ())
    }

    /// [`Scene::render`], calling `rows_done` with the image rows finished so far.
    #[must_use]
    pub fn render_with_progress(&self, config: &RenderConfig, rows_done: &(dyn Fn(usize) + Sync)) -> Rendered {
        render_scene_with_progress(config, &self.render_drops(), &self.world, self.background.as_ref(), rows_done)
    }
}
