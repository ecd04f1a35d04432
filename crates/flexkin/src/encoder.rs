//! Encoder model, online differentiator and encoder-resolution requirements.
