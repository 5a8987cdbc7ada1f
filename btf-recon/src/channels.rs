//! The three channel models of a reconstruction checked against the data's samplings.

use btf_color::ModelChannel;
use btf_model::LinearModel;

use crate::{Error, Result};

/// A cluster's three channel models in colour-model-11 order (`log_y`, `u_over_y`,
/// `v_over_y`). The channels may use different kinds or sizes of model.
pub type ChannelModels<'a> = [&'a dyn LinearModel; 3];

/// Checks that `models` are the log Y, U/Y, V/Y models in that order, on `lights` × `views`.
pub(crate) fn check_models(
    models: &ChannelModels<'_>,
    lights: &btf_core::Sampling,
    views: &btf_core::Sampling,
) -> Result<()> {
    for (c, model) in models.iter().enumerate() {
        let want = ModelChannel::ALL[c];
        if model.channel() != want {
            return Err(Error::mismatch(
                "channel models in colour-model-11 order",
                format!("{} as model {c}", want.name()),
                model.channel().name(),
            ));
        }
        // Directions are compared to 1e-6 rad: samplings written to files in f32 survive.
        if !model.lights().same_directions(lights, 1e-6)
            || !model.views().same_directions(views, 1e-6)
        {
            return Err(Error::mismatch(
                "samplings of the data (the model's)",
                format!(
                    "{}×{} directions ({} / {}) of the {} model",
                    model.lights().len(),
                    model.views().len(),
                    model.lights().name(),
                    model.views().name(),
                    want.name()
                ),
                format!("{}×{} ({} / {})", lights.len(), views.len(), lights.name(), views.name()),
            ));
        }
    }
    Ok(())
}
