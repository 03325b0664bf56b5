set terminal pngcairo noenhanced size 900,600 font 'Sans,10'
set output "/work/main/results/mt10-axes/report-defaults/tsne_harmodt-f-normalized_masks_sparsity_0_2_s1.png"
set title "t-SNE of task masks, harmodt-f-normalized/masks.sparsity=0.2/s1"
set xlabel "t-SNE 1"
set ylabel "t-SNE 2"
set offsets graph 0.15, graph 0.15, graph 0.1, graph 0.1
plot "/work/main/results/mt10-axes/report-defaults/tsne_harmodt-f-normalized_masks_sparsity_0_2_s1.dat" using 1:2 with points pt 7 ps 1.5 notitle, '' using 1:2:3 with labels offset 0,1 notitle
