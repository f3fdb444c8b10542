"""Specialize a small language model on generated instructions: a LoRA adapter for the relation prompt.

``nesyctl specialize`` fine-tunes low-rank adapters of a base model on the generator's ``bank`` split (never
``eval``), in the exact prompt the symbolic layer sends, and writes them as a GGUF adapter that llama.cpp
applies on top of the quantized base. Training needs the optional extra ``pip install 'nesyctl[specialize]'``
(transformers, peft); using a trained adapter needs nothing beyond llama-cpp-python.
"""
