motion:
  validation:
    profile: csv
    csv: /dev/null
