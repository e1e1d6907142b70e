pub fn run(_p: &std::path::Path, _j: bool) -> anyhow::Result<()> { anyhow::bail!("x") }
