//! Greedy (stub).
use crate::StrategyParams;
/// Greedy strategy.
#[derive(Debug, Clone)]
pub struct Greedy;
impl Greedy {
    /// New.
    pub fn new(_p: &StrategyParams) -> Self {
        Greedy
    }
}
impl crate::MeasurementStrategy for Greedy {
    fn name(&self) -> &str {
        "greedy"
    }
    fn select(
        &self,
        _m: &dyn btf_model::LinearModel,
        _b: &crate::Budget,
        _s: u64,
        _p: &dyn btf_io::Progress,
    ) -> crate::Result<crate::SampleSet> {
        Err(crate::Error::Parameter("todo".into()))
    }
}
