pub fn run(_b: &std::path::Path, _v: &[std::path::PathBuf], _m: usize, _dt: f64, _o: &std::path::Path) -> anyhow::Result<()> { anyhow::bail!("x") }
