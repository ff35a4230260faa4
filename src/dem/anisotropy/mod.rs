//! Cubic elastic anisotropy of bonded assemblies (under construction).
