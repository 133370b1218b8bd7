"""Monte Carlo campaigns on Dask: ``autoflight campaign`` (docs/campaigns.md)."""
