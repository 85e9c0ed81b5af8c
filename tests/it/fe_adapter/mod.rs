//! Decks into FE models: materials, rigid bodies, ties, the disc deck.

mod contact;
mod deck;
mod deck_disc;
mod deck_links;
mod pressure;
