grid:
  markers_x: 2
  markers_y: 3
  marker_length: 0.04
  separation: 0.01
  first_id: 0
