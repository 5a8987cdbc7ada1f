//! Dome-aware product sampling (stub).
use crate::StrategyParams;
/// Product strategy.
#[derive(Debug, Clone)]
pub struct Product;
impl Product {
    /// New.
    pub fn new(_p: &StrategyParams) -> Self {
        Product
    }
}
impl crate::MeasurementStrategy for Product {
    fn name(&self) -> &str {
        "product"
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
