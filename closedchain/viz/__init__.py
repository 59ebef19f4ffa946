"""Pictures of a mechanism and its singularities: matplotlib plots of scan results."""
