"""Film-recorder drivers, exposure sequencing and shoot jobs."""
