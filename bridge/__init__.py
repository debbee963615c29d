"""Blender side: conversion between bpy data and the engine, mesh writing, rendering."""
