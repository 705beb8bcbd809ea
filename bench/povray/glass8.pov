// glass8 of Peachey's report (scenes/glass8.scn) for POV-Ray 3.7, for the
// speed comparison in bench/povray_glass8.py. POV-Ray is left-handed, so every
// z is mirrored; its camera angle is the horizontal field of view,
// 2 atan(18 / 50) = 39.5978 degrees for portray's default 50 mm lens.
#version 3.7;

global_settings {
  assumed_gamma 1.0
  max_trace_level 10          // portray's depth limit
  adc_bailout 1/512           // portray's adaptive depth control threshold
  ambient_light rgb 1
}

camera {
  location <0, 1500, -4000>
  look_at <0, 400, 0>
  right x
  up y
  angle 39.5978
}

background { rgb 0.8 }       // light gray

// Light beam intensity 0.8 white at (0, 1000, -100) toward (0, 0, -2000)
light_source { <0, 1000, 100> color rgb 0.8 parallel point_at <0, 0, 2000> }

#declare Smoothest_shiniest_glass = material {
  texture {
    pigment { rgbf <1, 1, 1, 1> }
    finish { ambient 0 diffuse 0 reflection { 0 1 fresnel on } conserve_energy
             specular 1 roughness 0.0025 }
  }
  // Half-distance 1000: exponential fade, 1000 / ln 2.
  interior { ior 1.65 fade_distance 1442.695 fade_power 1001 }
}

#declare Liquid = material {
  texture {
    pigment { rgbf <0.6, 0.3, 0, 1> }
    finish { ambient 0 diffuse 0 reflection { 0 1 fresnel on } conserve_energy
             specular 1 roughness 0.0025 }
  }
  interior { ior 1.36 fade_distance 1442.695 fade_power 1001 }
}

#declare White = texture { pigment { rgb 1 } finish { ambient 0.3 diffuse 1 } }

// The wine glass: (cone + cylinder) + (cylinder + (cone - cone)).
union {
  cone { <0, 100, 0>, 0, <0, 39.5, 0>, 200 }
  cylinder { <0, 0, 0>, <0, 40.5, 0>, 200 }
  cylinder { <0, 350, 0>, <0, 50, 0>, 20 }
  difference {
    cone { <0, 300, 0>, 0, <0, 700, 0>, 300 }
    cone { <0, 320, 0>, 0, <0, 720, 0>, 300 }
  }
  material { Smoothest_shiniest_glass }
}

// The orange liquid, sharing its cone with the glass's inner cone.
cone { <0, 320, 0>, 0, <0, 600, 0>, 210 material { Liquid } }

// The horizontal slab and the vertical slab behind the glass.
box { <-2000, -40, -2000>, <2000, 0, 2000> texture { White } }
box { <-2000, 0, 1980>, <2000, 4000, 2020> texture { White } }
