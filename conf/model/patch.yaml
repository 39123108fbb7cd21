# Two stride-4 convolutions (80 -> 20 -> 5) to 64 map features, 256 x 256 MLP heads.
encoder: patch
map_features: 64
hidden: [256, 256]
init_scale: 0.5
