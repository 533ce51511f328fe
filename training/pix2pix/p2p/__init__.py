"""Library of the Prot2Prot pix2pix trainer; the entry points are the scripts
next to this package (training/pix2pix/train.py, export.py, evaluate.py and
the tools), which import it as `p2p` because Python puts a script's folder on
sys.path.

    paths       default locations (repository, dataset, caches, runs); no heavy imports
    data        dataset reader, size conversion, .npy cache, tensor conversions (as in Rust)
    networks    U-Net generator, 70x70 PatchGAN, weight init, the per-style head
    sketch_codes  the sketch's rare-element codes, as a pixel mask (numpy only)
    cpuinfo     this CPU's vendor and native bf16, from /proc/cpuinfo
    sessions    onnxruntime sessions as the Rust loader makes them (cpu, openvino-f32/-bf16)
    bf16        a model's bf16 (OpenVINO) reference tolerance
    options     train.py's command line
    aligned     (sketch, teacher) pairs as torch batches: data order, jitter, validation set
    model       the pix2pix model: nets, Adam, LR schedule, one training step, validation
    checkpoint  checkpoint format, atomic save, listing, loading
    logs        train.log / log.jsonl / progress bar
    run         one training run: directory, resume or warm start, validation, checkpoints, signals
"""
