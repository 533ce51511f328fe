openapi: 3.1.0
info:
  title: Prot2Prot render service
  version: 0.1.0
  summary: Photorealistic images of macromolecules from PDB/mmCIF structures.
  description: |
    The HTTP service is not implemented yet; this release ships the render
    library and the `prot2prot` command line (see README.md). The service's
    endpoints will be specified here when they exist.
paths: {}
