format: semfield-scene/1
name: terrace
projection: orthographic
pixel_size_um: 2.5195450204114165
um_per_unit: 1
detector: 4Q
segment_azimuths_deg: [-65, 205, 115, 25]
specimen_class: TPL
se_images: true
truth: truth
