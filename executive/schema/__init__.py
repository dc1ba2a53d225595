"""What users write and how it is checked: YAML and JSON read with each value's file, line and column, the
errors that point there, and ports (typed, ranged, documented parameters) that hold values to their form."""
