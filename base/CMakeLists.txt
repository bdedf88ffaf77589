# base/: the primitives every layer shares and nothing of the project's own
# beneath them: time and its conversions, the rate groups, the SPSC ring, the
# little-endian codec. Header-only, standard library only.
add_library(rigidlift_base INTERFACE)
target_include_directories(rigidlift_base INTERFACE ${PROJECT_SOURCE_DIR})
