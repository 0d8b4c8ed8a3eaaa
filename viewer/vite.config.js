// Builds the page into dist/ (or --outDir, as the CMake build does) with relative asset paths, so
// `clothmix view` can serve it from any directory.
import {defineConfig} from 'vite';

export default defineConfig({
  base: './',
  build: {
    target: 'es2022',
    chunkSizeWarningLimit: 1024,
    sourcemap: false,
  },
});
