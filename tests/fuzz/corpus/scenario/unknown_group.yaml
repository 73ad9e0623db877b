scale:
  bogus: {}
